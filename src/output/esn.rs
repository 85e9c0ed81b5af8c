//! The standard figures of an ESN or DJR report (SVG line charts against the thorax-pelvis angle).

use super::svg::{line_chart, Series};
use crate::msd::{EsnReport, UnitFrame};

/// The names of [`figures`], in order (the `<stem>.<name>.svg` files `kdfem esn` writes).
pub(crate) const FIGURE_NAMES: [&str; 6] = ["pressure", "compression", "shear", "rotation", "share", "muscles"];

/// The standard figures of a report: (file suffix, SVG), named as [`FIGURE_NAMES`].
pub fn figures(r: &EsnReport) -> Vec<(String, String)> {
    let units = ["L5Sacrum", "L4L5", "L3L4", "L2L3", "L1L2", "T12L1"];
    let pick = |f: &dyn Fn(&UnitFrame) -> f64| -> Vec<Series> {
        units
            .iter()
            .map(|u| Series {
                label: (*u).to_string(),
                points: r.frames.iter().filter_map(|fr| fr.units.get(*u).map(|x| (fr.angle_deg, f(x)))).collect(),
            })
            .collect()
    };
    let x = "thorax-pelvis angle (deg)";
    let mut out = vec![
        (FIGURE_NAMES[0].to_string(), line_chart("IVD pressure", x, "MPa", &pick(&|u| u.pressure_mpa))),
        (FIGURE_NAMES[1].to_string(), line_chart("Compression F_y", x, "N", &pick(&|u| u.compression_n))),
        (FIGURE_NAMES[2].to_string(), line_chart("Shear F_x", x, "N", &pick(&|u| u.shear_n))),
        (FIGURE_NAMES[3].to_string(), line_chart("Sagittal rotation R_z", x, "deg", &pick(&|u| u.r[2].to_degrees()))),
        (
            FIGURE_NAMES[4].to_string(),
            line_chart("Share of the L1-sacrum sagittal rotation", x, "fraction", &pick(&|u| u.sagittal_share)),
        ),
    ];
    let groups: Vec<String> =
        r.frames.first().map(|f| f.muscle_force_by_group_n.keys().cloned().collect()).unwrap_or_default();
    let gs: Vec<Series> = groups
        .iter()
        .map(|g| Series {
            label: g.clone(),
            points: r
                .frames
                .iter()
                .map(|f| (f.angle_deg, f.muscle_force_by_group_n.get(g).copied().unwrap_or(0.0)))
                .collect(),
        })
        .collect();
    out.push((FIGURE_NAMES[5].to_string(), line_chart("Muscle force by group", x, "N", &gs)));
    out
}
