//! The structured C3D8 grid the deck benchmarks generate (one `*NODE` block, upper-case types).

use std::io::Write;

/// Write the `*NODE` and `*ELEMENT` blocks of an n×n×n-element grid. With `wrap`, the node numbers
/// wrap around (modulo n) so that there are exactly n³ nodes as well as n³ elements — fine for a
/// parser benchmark, but the wrapped elements are inverted; without it the grid has (n+1)³ nodes
/// and every element is valid, as a checker benchmark needs.
pub fn write_c3d8_grid(w: &mut impl Write, n: usize, wrap: bool) -> std::io::Result<()> {
    let (m, count) = if wrap { (n, n) } else { (n + 1, n + 1) };
    let id = |i: usize, j: usize, k: usize| 1 + i % m + m * (j % m) + m * m * (k % m);
    writeln!(w, "*NODE, NSET=NALL")?;
    for k in 0..count {
        for j in 0..count {
            for i in 0..count {
                writeln!(
                    w,
                    "{}, {:.6}, {:.6}, {:.6}",
                    id(i, j, k),
                    i as f64 * 0.731,
                    j as f64 * 0.517,
                    k as f64 * 0.913
                )?;
            }
        }
    }
    writeln!(w, "*ELEMENT, TYPE=C3D8, ELSET=EALL")?;
    let mut e = 0;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                e += 1;
                writeln!(
                    w,
                    "{e}, {}, {}, {}, {}, {}, {}, {}, {}",
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1)
                )?;
            }
        }
    }
    writeln!(w, "*NSET, NSET=BOTTOM, GENERATE\n1, {}, 1", m * m)
}
