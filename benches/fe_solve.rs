//! Reduced FE solver throughput: a ≥10,000-element C3D8 Yeoh block compressed and sheared between a fixed base and
//! a prescribed top in ≥30 increments, plus the growth of the time over mesh sizes.
//!
//! `cargo bench --bench fe_solve` (env FE_BENCH_SIZES="10x10x10,16x16x16,20x20x25" to choose meshes,
//! FE_BENCH_INCREMENTS=30, FE_BENCH_THREADS=0 (auto) / 1 / 2 for the element loop,
//! FE_BENCH_FACTOR_THREADS=1 / 2 for the factorisation, FE_BENCH_ORDERING=auto / amd / nd / metis, KDFEM_LOG=kdfem::profile=debug for the time split, FE_BENCH_INP=dir to also write each mesh as a
//! CalculiX deck `<dir>/fe_solve_<size>.inp` with the same material, boundary conditions and fixed increments,
//! for timing `ccx` side by side).

use kdfem::fe::mesh::brick;
use kdfem::fe::{solve, Dof, FeModel, Material, Ordering, Prescribed, SolverOptions, Step};
use std::time::Instant;

fn model(n: [usize; 3], increments: usize) -> FeModel {
    let l = [n[0] as f64, n[1] as f64, n[2] as f64];
    let mesh = brick(n, l, false);
    let mut m = FeModel::from_mesh(&mesh, Material::Yeoh { c: YEOH, d1: D1, fibre: None });
    let mut st = Step::new("compress", increments);
    for (i, p) in mesh.nodes.iter().enumerate() {
        if p[2].abs() < 1e-9 {
            for dir in 0..3 {
                st.prescribed.push(Prescribed { dof: Dof::Node { node: i, dir }, value: 0.0, amplitude: None });
            }
        } else if (p[2] - l[2]).abs() < 1e-9 {
            let vals = [0.1 * l[2], 0.0, -0.2 * l[2]];
            for (dir, v) in vals.iter().enumerate() {
                st.prescribed.push(Prescribed { dof: Dof::Node { node: i, dir }, value: *v, amplitude: None });
            }
        }
    }
    m.steps.push(st);
    m
}

const YEOH: [f64; 3] = [0.0146, -0.0189, 0.041];
const D1: f64 = 0.05;

/// The same problem as a CalculiX deck: C3D8, *HYPERELASTIC YEOH, base fixed, top displaced, `incs` fixed
/// increments (*STATIC, DIRECT).
fn ccx_deck(m: &FeModel, incs: usize) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("*HEADING\nfe_solve benchmark block\n*NODE, NSET=NALL\n");
    for (i, x) in m.nodes.iter().enumerate() {
        let _ = writeln!(s, "{}, {:.9e}, {:.9e}, {:.9e}", i + 1, x[0], x[1], x[2]);
    }
    s.push_str("*ELEMENT, TYPE=C3D8, ELSET=EALL\n");
    for (i, e) in m.elements.iter().enumerate() {
        let ids: Vec<String> = e.nodes.iter().map(|n| (n + 1).to_string()).collect();
        let _ = writeln!(s, "{}, {}", i + 1, ids.join(", "));
    }
    let _ = write!(
        s,
        "*MATERIAL, NAME=YEOH\n*HYPERELASTIC, YEOH\n{:e}, {:e}, {:e}, {:e}, 0., 0.\n*SOLID SECTION, ELSET=EALL, MATERIAL=YEOH\n",
        YEOH[0], YEOH[1], YEOH[2], D1
    );
    let dt = 1.0 / incs as f64;
    let _ = write!(s, "*STEP, NLGEOM, INC=1000\n*STATIC, DIRECT\n{dt:e}, 1.0\n*BOUNDARY\n");
    for st in &m.steps {
        for p in &st.prescribed {
            if let Dof::Node { node, dir } = p.dof {
                let _ = writeln!(s, "{}, {}, {}, {:e}", node + 1, dir + 1, dir + 1, p.value);
            }
        }
    }
    s.push_str("*NODE PRINT, NSET=NALL, FREQUENCY=1000\nU\n*END STEP\n");
    s
}

fn main() {
    kdfem::init_logging();
    let incs: usize = std::env::var("FE_BENCH_INCREMENTS").ok().and_then(|s| s.parse().ok()).unwrap_or(30);
    let threads: usize = std::env::var("FE_BENCH_THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let factor_threads: usize = std::env::var("FE_BENCH_FACTOR_THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let ordering = match std::env::var("FE_BENCH_ORDERING").as_deref() {
        Ok("amd") => Ordering::Amd,
        Ok("nd") => Ordering::NestedDissection,
        Ok("metis") => Ordering::Metis,
        _ => Ordering::Auto,
    };
    let sizes = std::env::var("FE_BENCH_SIZES").unwrap_or_else(|_| "10x10x10,16x16x16,20x20x25".into());
    for spec in sizes.split(',') {
        let n: Vec<usize> = spec.split('x').filter_map(|s| s.parse().ok()).collect();
        if n.len() != 3 {
            eprintln!("bad size {spec}");
            continue;
        }
        let m = model([n[0], n[1], n[2]], incs);
        if let Ok(dir) = std::env::var("FE_BENCH_INP") {
            let path = std::path::Path::new(&dir).join(format!("fe_solve_{spec}.inp"));
            if let Err(e) = std::fs::write(&path, ccx_deck(&m, incs)) {
                eprintln!("cannot write {}: {e}", path.display());
            }
        }
        let t = Instant::now();
        match solve(&m, &SolverOptions { threads, factor_threads, ordering, ..Default::default() }) {
            Ok(sol) => {
                let iters: usize = sol.increments.iter().map(|r| r.iterations).sum();
                let s = t.elapsed().as_secs_f64();
                let l = sol.linear.first().copied().unwrap_or_default();
                println!(
                    "fe_solve {spec} ({ordering:?}): {} LDLT + {} GMRES ({:.1} s, factor nnz {}, ordering {})",
                    l.ldlt, l.krylov, l.ldlt_s, l.factor_nnz, l.ordering
                );
                println!(
                    "fe_solve {spec}: {} elements, {} nodes, {} increments, {iters} Newton iterations: {s:.2} s ({:.3} s/increment, {:.3} s/iteration), top corner u = {:?}",
                    m.elements.len(),
                    m.nodes.len(),
                    sol.increments.len(),
                    s / sol.increments.len().max(1) as f64,
                    s / iters.max(1) as f64,
                    sol.displacements.last()
                );
            }
            Err(e) => println!("fe_solve {spec}: failed: {e}"),
        }
    }
}
