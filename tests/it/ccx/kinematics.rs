//! CalculiX 2.20 runs the calculix-dialect kinematics-only deck (rigid vertebrae) of a 0° → −30°
//! flexion: it finishes, ignores no card, and its final RP displacements and rotations equal the
//! replayed VKS (1e-4 mm, 1e-6 rad; ccx prints about 7 significant digits).

use crate::common::ccx_or_skip;

use kdfem::anatomy::Segment;
use kdfem::inp::{self, Dialect};
use kdfem::kinematics::{rotvec_to_matrix, Pose};
use kdfem::translate::{replay, translate, TranslateOptions};
use nalgebra::Vector3;
use std::collections::HashMap;

#[test]
#[ignore = "full tier (make test-all): runs CalculiX"]
fn ccx_runs_the_kinematics_deck_and_reproduces_the_vks() {
    let Some(ccx) = ccx_or_skip() else { return };
    let h = kdfem::msd_io::read_str(
        kdfem::commands::SAMPLE_MSD,
        "sample_flexion_djr.txt".as_ref(),
        kdfem::msd_io::Format::Auto,
    )
    .unwrap();
    assert_eq!(h.input_angle_deg.as_ref().unwrap().last().copied(), Some(-30.0));
    let deck = translate(&h, &TranslateOptions { dialect: Dialect::Calculix, ..Default::default() }).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("kin.inp");
    std::fs::write(&path, inp::write(&deck, Dialect::Calculix).unwrap()).unwrap();
    let run = kdfem::ccx::run(&ccx, &path).unwrap();
    assert_eq!(run.status, 0, "ccx failed:\n{}", run.log);
    assert!(run.ignored.is_empty(), "ccx ignored cards: {:?}", run.ignored);
    assert!(run.errors.is_empty(), "ccx errors: {:?}", run.errors);
    assert!(run.log.contains("Job finished"), "ccx did not finish:\n{}", run.log);

    let tables = kdfem::ccx::parse_dat(&run.dat);
    let t_end = *h.times.last().unwrap() - h.times[0] + 1.0; // step 1 lasts 1 s
    let last = |set: &str| -> HashMap<u64, Vector3<f64>> {
        let t = tables.iter().rfind(|t| t.quantity == "displacements" && t.set == set).expect("a displacement table");
        assert!((t.time - t_end).abs() < 1e-6, "last table at {} not {}", t.time, t_end);
        t.rows.iter().map(|(id, v)| (*id, Vector3::new(v[0], v[1], v[2]))).collect()
    };
    let u = last("SURFACE_NODES");
    let rot = last("ROT_NODES");

    let m = replay(&deck).unwrap();
    let k = m.times.len() - 1;
    let ids = kdfem::translate::deck::Numbering::default();
    let mut ccx_poses: HashMap<Segment, (Pose, Option<Pose>)> = HashMap::new();
    for (seg, series) in &m.prescribed {
        let p = series[k];
        let got_u = u[&ids.rp(*seg)];
        let got_r = rot[&ids.rot(*seg)];
        assert!((got_u - p.disp).norm() < 1e-4, "{seg:?}: ccx U {got_u:?} vs {:?}", p.disp);
        assert!((got_r - p.rot).norm() < 1e-6, "{seg:?}: ccx rotation {got_r:?} vs {:?}", p.rot);
        // Rebuild the node poses from ccx's own numbers.
        let start = m.poses[seg][0];
        let rm = rotvec_to_matrix(&got_r);
        let inf = start.inferior.map(|p0| Pose { r: p0.r + got_u / 1000.0, axes: rm * p0.axes });
        let sup = start.superior.map(|p0| {
            let id = if start.inferior.is_some() { ids.sup(*seg) } else { ids.rp(*seg) };
            Pose { r: p0.r + u[&id] / 1000.0, axes: rm * p0.axes }
        });
        ccx_poses.insert(*seg, (inf.unwrap_or_else(Pose::identity), sup));
    }
    let last_frame = h.len() - 1;
    for (unit, series) in &h.units {
        let (Some(lo), Some(up)) = (ccx_poses.get(&unit.lower()), ccx_poses.get(&unit.upper())) else { continue };
        let v = lo.1.unwrap().relative(&up.0);
        let want = series.vks[last_frame];
        assert!((v.t - want.t).norm() < 1e-7, "{unit}: T from ccx {:?} vs {:?}", v.t, want.t);
        assert!((v.r - want.r).norm() < 2e-6, "{unit}: R from ccx {:?} vs {:?}", v.r, want.r);
    }
}
