//! Disc stiffness functions (Jaradat 2022, table 2.2 with the §3.2 [choice] readings) and the elastic wrench (eqs. 2.4-2.5).
//!
//! Rotations in degrees, moments in N·m (resisting sign built in); translations in m, secant stiffnesses in N/m.
//! **[choice] blend at θz = 0:** the constant terms of the flexion (0.1885) and extension (0.0296) branches are
//! subtracted, so M_fe(0) = 0 from both sides (the moment is continuous, its slope jumps from −0.1876 to
//! −0.9036 N·m/°). This is the only reading under which an unloaded disc sits at zero rotation. The slope kink
//! is kept as it is (no blend): the ESN solver treats it as a nonsmooth equilibrium (active set, src/msd/solve.rs).
//! A C1 blend of the slope would put a fold of the equilibrium manifold (singular FDK Jacobian) inside the blend
//! band, which is where the optimum then sits. The 5× jump between E_post(0) and E_ant(0) in shear is blended
//! with a C1 smoothstep over ±0.1 mm; outside that band the table's polynomials are used unchanged.

use nalgebra::Vector3;

/// Flexion branch (θz < 0), constant removed: N·m.
pub(crate) fn m_flex(th_deg: f64) -> f64 {
    -0.1876 * th_deg + 0.163 * th_deg * th_deg
}
/// Extension branch (θz > 0), constant removed: N·m.
pub(crate) fn m_ext(th_deg: f64) -> f64 {
    -0.9036 * th_deg - 0.229 * th_deg * th_deg
}
/// Slope of the flexion branch at θz = 0⁻ (N·m/°).
pub(crate) const SLOPE_FLEX0: f64 = -0.1876;
/// Slope of the extension branch at θz = 0⁺ (N·m/°).
pub(crate) const SLOPE_EXT0: f64 = -0.9036;
/// Band around the kink (deg) within which a failing solve names a unit as sitting at it.
pub(crate) const KINK_BAND_DEG: f64 = 0.25;
/// Half-width of the blend between the posterior and anterior shear branches (m).
pub(crate) const BLEND_SHEAR: f64 = 1e-4;

/// C1 smoothstep weight of the positive branch: 0 below −δ, 1 above +δ.
fn weight(x: f64, d: f64) -> f64 {
    let t = ((x + d) / (2.0 * d)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Flexion-extension moment (N·m) at θz (deg): the flexion branch below 0, the extension branch from 0 (both
/// vanish at 0, so the moment is continuous; its slope jumps there).
pub(crate) fn m_fe(th_deg: f64) -> f64 {
    if th_deg < 0.0 {
        m_flex(th_deg)
    } else {
        m_ext(th_deg)
    }
}

/// Anterior-posterior secant stiffness (N/m) at T_x (m): posterior at |T_x|, anterior, blended over ±[`BLEND_SHEAR`].
pub(crate) fn e_ap(tx: f64) -> f64 {
    let w = weight(tx, BLEND_SHEAR);
    (1.0 - w) * e_post(tx.abs()) + w * e_ant(tx)
}
/// Axial rotation moment (N·m) at θy (deg).
pub(crate) fn m_axial(th_deg: f64) -> f64 {
    -2.5569 * th_deg - 0.02899 * th_deg.powi(3)
}
/// Lateral bending moment (N·m) at θx (deg).
pub(crate) fn m_lat(th_deg: f64) -> f64 {
    -0.76169 * th_deg - 0.024036 * th_deg.powi(3)
}
/// Compression secant stiffness (N/m) at the signed T_y − h0 (m).
pub(crate) fn e_comp(ty: f64) -> f64 {
    4.0e5 - 3.92e8 * ty + 2.455e12 * ty * ty
}
/// Anterior shear secant stiffness (N/m), T_x > 0 (m).
pub(crate) fn e_ant(tx: f64) -> f64 {
    3.45e5 + 2.005e8 * tx - 6.0942e9 * tx * tx
}
/// Posterior shear secant stiffness (N/m) evaluated at |T_x| (m).
pub(crate) fn e_post(abs_tx: f64) -> f64 {
    6.8e4 + 1.325e8 * abs_tx + 7.8125e9 * abs_tx * abs_tx
}
/// Lateral shear secant stiffness (N/m) evaluated at |T_z| (m).
pub(crate) fn e_lat(abs_tz: f64) -> f64 {
    1.11e5 + 4.235e8 * abs_tz - 7.41e10 * abs_tz * abs_tz
}

/// Anterior shear polynomial stays positive below this T_x (m): root of 3.45e5 + 2.005e8 x − 6.0942e9 x².
pub(crate) const ANT_LIMIT: f64 = 0.034_54;
/// Lateral shear polynomial stays positive below this |T_z| (m).
pub(crate) const LAT_LIMIT: f64 = 0.005_96;

/// Elastic force (N) and moment (N·m) on the upper node, lower-node frame, for the VKS (t, r) of a unit
/// with zero-load height `h0`; `Err` names the DOF whose polynomial left its positive range.
pub(crate) fn elastic_wrench(
    t: &Vector3<f64>,
    r: &Vector3<f64>,
    h0: f64,
) -> Result<(Vector3<f64>, Vector3<f64>), &'static str> {
    let tx = t.x;
    let ty = t.y - h0;
    let tz = t.z;
    if tx >= ANT_LIMIT {
        return Err("anterior shear T_x beyond 34.5 mm, where E_ant turns negative");
    }
    if tz.abs() >= LAT_LIMIT {
        return Err("lateral shear |T_z| beyond 5.96 mm, where E_lat turns negative");
    }
    let ex = e_ap(tx);
    let f = Vector3::new(-ex * tx, -e_comp(ty) * ty, -e_lat(tz.abs()) * tz);
    let d = r.map(f64::to_degrees);
    let m = Vector3::new(m_lat(d.x), m_axial(d.y), m_fe(d.z));
    Ok((f, m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomials_against_hand_values() {
        // θz = −6°: 0.1876·6 + 0.163·36 = 1.1256 + 5.868 = 6.9936 N·m (7.18 with the constant kept).
        assert!((m_flex(-6.0) - 6.9936).abs() < 1e-12);
        // θz = +2°: −1.8072 − 0.916 = −2.7232.
        assert!((m_ext(2.0) + 2.7232).abs() < 1e-12);
        // θy = 1°: −2.5569 − 0.02899 = −2.58589; θx = −2°: 1.52338 + 0.192288 = 1.715668.
        assert!((m_axial(1.0) + 2.58589).abs() < 1e-12);
        assert!((m_lat(-2.0) - 1.715_668).abs() < 1e-12);
        // docs/theory/esn.md, ESN: E_comp·|T_y| = 855 N at −0.585 mm and 1305 N at −0.698 mm (to ≈1 %).
        let f585 = e_comp(-0.585e-3) * 0.585e-3;
        let f698 = e_comp(-0.698e-3) * 0.698e-3;
        assert!((f585 - 855.0).abs() < 10.0, "{f585}");
        assert!((f698 - 1305.0).abs() < 15.0, "{f698}");
        // 1 mm: E_ant = 3.45e5 + 2.005e5 − 6094.2 = 539_405.8; E_post = 6.8e4 + 1.325e5 + 7812.5 = 208_312.5;
        // E_lat = 1.11e5 + 4.235e5 − 74_100 = 460_400.
        assert!((e_ant(1e-3) - 539_405.8).abs() < 1e-6);
        assert!((e_post(1e-3) - 208_312.5).abs() < 1e-6);
        assert!((e_lat(1e-3) - 460_400.0).abs() < 1e-6);
        assert!(e_ant(ANT_LIMIT - 1e-5) > 0.0 && e_ant(ANT_LIMIT + 1e-5) < 0.0);
        assert!(e_lat(LAT_LIMIT - 1e-5) > 0.0 && e_lat(LAT_LIMIT + 1e-5) < 0.0);
        // The branches are the table's on either side of 0 (no blend), and meet at 0 with M = 0.
        assert_eq!(m_fe(-0.01), m_flex(-0.01));
        assert_eq!(m_fe(0.01), m_ext(0.01));
        assert_eq!(m_fe(0.0), 0.0);
        // One-sided slopes at 0 by hand: the linear coefficients.
        assert!(((m_fe(-1e-7) - m_fe(0.0)) / -1e-7 - SLOPE_FLEX0).abs() < 1e-6);
        assert!(((m_fe(1e-7) - m_fe(0.0)) / 1e-7 - SLOPE_EXT0).abs() < 1e-6);
        // Outside the shear blend band the branches are the table's; at 0 the blend is the mean of both.
        assert_eq!(e_ap(2e-4), e_ant(2e-4));
        assert_eq!(e_ap(-2e-4), e_post(2e-4));
        assert!((e_ap(0.0) - 0.5 * (3.45e5 + 6.8e4)).abs() < 1e-9);
    }

    #[test]
    fn wrench_resists_and_vanishes_at_zero_load() {
        let h0 = 0.00736;
        let (f, m) = elastic_wrench(&Vector3::new(0.0, h0, 0.0), &Vector3::zeros(), h0).unwrap();
        assert_eq!(f, Vector3::zeros());
        assert_eq!(m, Vector3::zeros());
        let (f, m) =
            elastic_wrench(&Vector3::new(-1e-3, h0 - 0.5e-3, 1e-3), &Vector3::new(0.0, 0.0, -0.1), h0).unwrap();
        assert!(f.x > 0.0 && f.y > 0.0 && f.z < 0.0 && m.z > 0.0);
        assert!(elastic_wrench(&Vector3::new(0.0, h0, 0.007), &Vector3::zeros(), h0).is_err());
    }
}
