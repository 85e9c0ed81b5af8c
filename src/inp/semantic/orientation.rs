//! `*ORIENTATION` as a local frame: rectangular (points a, b and an optional origin) or cylindrical (axis
//! through a and b), with the optional second line's extra rotation about one local axis, and the
//! `LOCAL DIRECTIONS` lines.

use crate::inp::resolve::{rectangular_axes, Orientation};
use crate::inp::{real, Card};
use nalgebra::Vector3;

/// Local frame of `o` at point `x` (x matters only for a cylindrical system): rows e1, e2, e3 in global
/// components, or why it cannot be formed.
pub fn frame(o: &Orientation, x: &[f64; 3]) -> Result<[[f64; 3]; 3], String> {
    let first = reals_of_line(&o.card, 0);
    if first.len() < 6 {
        return Err(format!("*ORIENTATION {}: expected the points a and b (6 numbers)", o.name));
    }
    let a = [first[0], first[1], first[2]];
    let b = [first[3], first[4], first[5]];
    let mut f = match o.system.as_str() {
        "RECTANGULAR" | "" => {
            let c = if first.len() >= 9 { [first[6], first[7], first[8]] } else { [0.0; 3] };
            rectangular_axes(&a, &b, &c).ok_or_else(|| format!("*ORIENTATION {}: degenerate points", o.name))?
        }
        "CYLINDRICAL" => {
            let (a, b, x) = (Vector3::from(a), Vector3::from(b), Vector3::from(*x));
            let ez = (b - a).try_normalize(1e-14).ok_or_else(|| format!("*ORIENTATION {}: a = b", o.name))?;
            let d = x - a;
            let er = (d - d.dot(&ez) * ez)
                .try_normalize(1e-14)
                .ok_or_else(|| format!("*ORIENTATION {}: a point lies on the cylinder axis", o.name))?;
            [er.into(), ez.cross(&er).into(), ez.into()]
        }
        other => return Err(format!("*ORIENTATION {}: SYSTEM={other} not modelled", o.name)),
    };
    // Optional second line "axis, angle": an extra rotation about one local axis.
    let rot = reals_of_line(&o.card, 1);
    if rot.len() == 2 && rot[1] != 0.0 {
        let k = (rot[0] as usize).clamp(1, 3) - 1;
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let (s, c) = rot[1].to_radians().sin_cos();
        let (ei, ej) = (f[i], f[j]);
        f[i] = std::array::from_fn(|m| c * ei[m] + s * ej[m]);
        f[j] = std::array::from_fn(|m| -s * ei[m] + c * ej[m]);
    }
    Ok(f)
}

/// The local direction lines of an orientation (`LOCAL DIRECTIONS=n`): data lines with three numbers after the first.
pub fn directions(o: &Orientation) -> Vec<[f64; 3]> {
    (1..o.card.data.len())
        .map(|i| reals_of_line(&o.card, i))
        .filter(|v| v.len() == 3)
        .map(|v| [v[0], v[1], v[2]])
        .collect()
}

fn reals_of_line(card: &Card, i: usize) -> Vec<f64> {
    card.data.get(i).map(|l| l.fields().filter(|f| !f.is_empty()).filter_map(real).collect()).unwrap_or_default()
}
