//! VTU output: the files written for a homogeneous deformation parse back with the right structure, counts,
//! displacements (x − X = H X) and per-element max principal log strain (ln of the largest stretch).

use kdfem::fe::mesh::brick;
use kdfem::fe::{solve, Dof, FeModel, Material, Prescribed, SolverOptions, Step};

/// Text of the first `<tag …>…</tag>` whose opening tag contains `attr`, as (opening tag, body).
fn element<'a>(xml: &'a str, tag: &str, attr: &str) -> (&'a str, &'a str) {
    let mut rest = xml;
    loop {
        let open = rest.find(&format!("<{tag}")).unwrap_or_else(|| panic!("no <{tag} {attr}>"));
        let head_end = open + rest[open..].find('>').expect("tag closes");
        let head = &rest[open..=head_end];
        let body_start = head_end + 1;
        let close = body_start + rest[body_start..].find(&format!("</{tag}>")).expect("closing tag");
        if head.contains(attr) {
            return (head, &rest[body_start..close]);
        }
        rest = &rest[close..];
    }
}

fn attr(head: &str, name: &str) -> String {
    let k = head.find(&format!("{name}=\"")).unwrap_or_else(|| panic!("no {name} in {head}")) + name.len() + 2;
    head[k..k + head[k..].find('"').unwrap()].to_string()
}

fn numbers(body: &str) -> Vec<f64> {
    body.split_whitespace().map(|t| t.parse().expect("number")).collect()
}

#[test]
fn vtu_series_of_a_homogeneous_stretch_parses_back() {
    let mesh = brick([2, 3, 2], [2.0, 3.0, 1.0], false);
    let mut m = FeModel::from_mesh(&mesh, Material::linear_elastic(10.0, 0.3));
    // x = (I + H) X with H = diag(0.2, −0.1, −0.05) on the boundary; the interior follows (patch test).
    let h = [0.2, -0.1, -0.05];
    let mut st = Step::new("stretch", 2);
    let l = [2.0, 3.0, 1.0];
    for (i, x) in mesh.nodes.iter().enumerate() {
        if (0..3).any(|d| x[d].abs() < 1e-9 || (x[d] - l[d]).abs() < 1e-9) {
            for d in 0..3 {
                st.prescribed.push(Prescribed {
                    dof: Dof::Node { node: i, dir: d },
                    value: h[d] * x[d],
                    amplitude: None,
                });
            }
        }
    }
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions { keep_fields: true, ..Default::default() }).expect("solves");
    let dir = tempfile::tempdir().unwrap();
    let paths = kdfem::output::vtu::write_vtu(&sol, &m, &dir.path().join("brick")).expect("writes");
    assert_eq!(paths.len(), 3, "two increments and the collection");
    let pvd = std::fs::read_to_string(&paths[2]).unwrap();
    assert!(pvd.contains("type=\"Collection\""));
    assert_eq!(pvd.matches("<DataSet").count(), 2);
    assert!(pvd.contains("file=\"brick_0001.vtu\"") && pvd.contains("file=\"brick_0002.vtu\""));
    for (k, s) in [(0usize, 0.5), (1, 1.0)] {
        let xml = std::fs::read_to_string(&paths[k]).unwrap();
        assert!(xml.starts_with("<?xml") && xml.contains("<VTKFile type=\"UnstructuredGrid\""));
        let (piece, _) = element(&xml, "Piece", "NumberOfPoints");
        assert_eq!(attr(piece, "NumberOfPoints"), "36");
        assert_eq!(attr(piece, "NumberOfCells"), "12");
        let (_, pts) = element(&xml, "DataArray", "NumberOfComponents=\"3\" format");
        let pts = numbers(pts);
        assert_eq!(pts.len(), 3 * 36);
        let (_, conn) = element(&xml, "DataArray", "Name=\"connectivity\"");
        let conn = numbers(conn);
        assert_eq!(conn.len(), 12 * 8);
        assert!(conn.iter().all(|c| (0.0..36.0).contains(c)));
        let (_, off) = element(&xml, "DataArray", "Name=\"offsets\"");
        assert_eq!(numbers(off), (1..=12).map(|i| 8.0 * i as f64).collect::<Vec<_>>());
        let (_, types) = element(&xml, "DataArray", "Name=\"types\"");
        assert!(numbers(types).iter().all(|&t| t == 12.0) && numbers(types).len() == 12);
        let (_, u) = element(&xml, "DataArray", "Name=\"U\"");
        let u = numbers(u);
        for p in 0..36 {
            for d in 0..3 {
                let want = s * h[d] * pts[3 * p + d];
                assert!(
                    (u[3 * p + d] - want).abs() < 1e-9,
                    "increment {k} point {p} dof {d}: {} vs {want}",
                    u[3 * p + d]
                );
            }
        }
        let (_, e) = element(&xml, "DataArray", "Name=\"max_principal_log_strain\"");
        let e = numbers(e);
        assert_eq!(e.len(), 12);
        let want = (1.0 + s * h[0]).ln();
        assert!(e.iter().all(|v| (v - want).abs() < 1e-9), "increment {k}: {e:?} vs {want}");
    }
}
