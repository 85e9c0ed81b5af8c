//! The single-DOF harness of the FE disc (issue 17): from standing, L4L5 is moved in one VKS component and
//! the abaqus deck with the disc is solved by our FE solver.

use kdfem::commands::harness::{run_case, table_value, DofCase};

/// The ESN's standing L4L5 nucleus pressure on the default subject (docs/guide/esn.md), MPa.
const P0: f64 = 1.05;

#[test]
fn axial_compression_is_resisted_by_the_pressurised_nucleus_and_stiffens() {
    let case = |value| DofCase { name: "axial compression", dof: 1, value };
    let small = run_case(&case(-0.2), 1, P0).unwrap();
    let large = run_case(&case(-0.5), 1, P0).unwrap();
    for r in [&small, &large] {
        eprintln!("{r:?}: {:.0} N/mm, table 2.2 ratio {:.2}", r.fe_stiffness(), r.ratio());
        assert!(r.fe_stiffness() > 0.0, "{r:?}");
        // Step 1 brings the nucleus to p0 (the cavity's pressure is prescribed there).
        assert!((r.pressure_standing - P0).abs() < 1e-6 * P0, "{}", r.pressure_standing);
        // Compression pushes the endplates into the incompressible fluid: its pressure rises.
        assert!(r.pressure > r.pressure_standing, "{r:?}");
    }
    // Stiffening under load, as in vitro and in table 2.2 (E_comp grows with |T_y|).
    assert!(large.fe_stiffness() > small.fe_stiffness());
    assert!(large.pressure > small.pressure);
    // The annulus fibres are exponential, pre-stretched by the nucleus pressure: a lower p0 leaves the disc
    // softer (the in vitro comparison, 1-3 kN/mm, is in `make validate`).
    let soft = run_case(&case(-0.2), 1, 0.5).unwrap();
    eprintln!("p0 0.5 MPa: {:.0} N/mm", soft.fe_stiffness());
    assert!(soft.fe_stiffness() > 0.0 && soft.fe_stiffness() < small.fe_stiffness());
    // Table 2.2 by hand at −0.2 mm: E = 4e5 + 3.92e8·2e-4 + 2.455e12·4e-8 = 576,600 N/m → 115.32 N.
    assert!((small.table - 115.32).abs() < 1e-6, "{}", small.table);
}

#[test]
fn flexion_and_extension_moments_resist_the_rotation() {
    for value in [-2.0, 2.0] {
        let r = run_case(&DofCase { name: "flexion/extension", dof: 5, value }, 1, P0).unwrap();
        eprintln!("{r:?}: FE {:.2} N·m, table {:.2} N·m", r.fe, r.table);
        // The disc's moment on L4 opposes the rotation, as table 2.2's: M_fe(−2°) = 0.3752 + 0.652 = 1.0272
        // N·m, M_fe(+2°) = −1.8072 − 0.916 = −2.7232 N·m.
        assert!(r.fe * value < 0.0 && r.table * value < 0.0, "{r:?}");
    }
    assert!((table_value(&DofCase { name: "", dof: 5, value: -2.0 }) - 1.0272).abs() < 1e-9);
}
