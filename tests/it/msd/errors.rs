//! Each layer's typed error reaches the command line as the README's exit code, with the typed error kept as
//! its source.

use kdfem::anatomy::subject::Subject;
use kdfem::msd::{solve, Activity, Criterion, EsnError, Model, SolveOptions};
use std::error::Error as _;

fn esn(opts: SolveOptions) -> kdfem::Error {
    let act = Activity::flexion(0.0, -2.0, 1.0);
    match solve(&Subject::default_subject(), &act, Model::Esn, Criterion::Cubic, &opts) {
        Ok(_) => panic!("the solve was expected to fail"),
        Err(e) => e,
    }
}

#[test]
fn an_esn_solve_without_equilibrium_exits_3_and_keeps_its_frame() {
    // One Newton iteration cannot reach the 1e-6 N residual from the unloaded start of frame 0, and the
    // continuation sub-steps get one iteration each too, so frame 0 has no equilibrium.
    let e = esn(SolveOptions { max_iterations: 1, ..SolveOptions::default() });
    assert_eq!(e.exit_code(), 3, "{e}");
    let typed = e.source().and_then(|s| s.downcast_ref::<EsnError>()).expect("the typed ESN error is the source");
    match typed {
        EsnError::NoEquilibrium { frame, angle_deg, .. } => {
            assert_eq!(*frame, 0);
            assert_eq!(*angle_deg, 0.0);
        }
        other => panic!("expected NoEquilibrium, got {other:?}"),
    }
    assert!(e.to_string().starts_with("kdfem esn: frame 0 (θ_TP = 0°)"), "{e}");
}

#[test]
fn refused_esn_options_exit_2() {
    let e = esn(SolveOptions { tolerance: 0.0, ..SolveOptions::default() });
    assert_eq!(e.exit_code(), 2, "{e}");
}

#[test]
fn fe_errors_map_to_exit_1_for_a_bad_model_and_3_for_a_diverged_solve() {
    use kdfem::fe::FeError;
    let bad: kdfem::Error = FeError::Model("element 7 is inverted".into()).into();
    assert_eq!(bad.exit_code(), 1);
    let diverged: kdfem::Error = FeError::Diverged {
        step: 1,
        step_name: "Motion".into(),
        increment: 3,
        time: 0.5,
        dt: 1e-5,
        reason: "residual grew".into(),
        residual: 1.0,
        tolerance: 1e-5,
        worst_node: 12,
        worst_element: None,
    }
    .into();
    assert_eq!(diverged.exit_code(), 3);
    assert!(diverged.source().and_then(|s| s.downcast_ref::<FeError>()).is_some());
}
