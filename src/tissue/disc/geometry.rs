//! Table 3.1 of the dissertation: the annulus outline and thickness at the two endplates.
//!
//! In the endplate plane (x anterior, z right lateral, mm) the outer outline is the ellipse of
//! half-axes depth/2 (x) and width/2 (z); the annulus thickness along the ray at angle φ from
//! anterior (towards the right) is t(φ) = cos²φ·t_ant|post + sin²φ·t_right|left, which equals the
//! table value in each of the four anatomical directions and is smooth between them.

/// Outline of the disc at one endplate (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outline {
    /// Lateral width (z).
    pub width: f64,
    /// Anterior-posterior depth (x).
    pub depth: f64,
    /// Annulus thickness, anterior (+x).
    pub anterior: f64,
    /// Annulus thickness, posterior (−x).
    pub posterior: f64,
    /// Annulus thickness, left lateral (−z).
    pub left: f64,
    /// Annulus thickness, right lateral (+z).
    pub right: f64,
}

impl Outline {
    /// Table 3.1, L4 endplate (the disc's superior face).
    pub const L4: Outline = Outline { width: 45.0, depth: 34.5, anterior: 5.0, posterior: 4.4, left: 8.9, right: 8.4 };
    /// Table 3.1, L5 endplate (the disc's inferior face).
    pub const L5: Outline = Outline { width: 45.0, depth: 33.0, anterior: 4.8, posterior: 4.2, left: 8.9, right: 8.4 };

    /// An outline of the given width and depth with the table 3.1 thickness ratios
    /// (anterior/depth 0.145, posterior/depth 0.128, left/width 0.198, right/width 0.186).
    pub fn from_ratios(width: f64, depth: f64) -> Outline {
        Outline {
            width,
            depth,
            anterior: 0.145 * depth,
            posterior: 0.128 * depth,
            left: 0.198 * width,
            right: 0.186 * width,
        }
    }
    /// Linear blend `self` → `other` at fraction `g` ∈ [0, 1].
    pub fn lerp(&self, other: &Outline, g: f64) -> Outline {
        let l = |a: f64, b: f64| a + (b - a) * g;
        Outline {
            width: l(self.width, other.width),
            depth: l(self.depth, other.depth),
            anterior: l(self.anterior, other.anterior),
            posterior: l(self.posterior, other.posterior),
            left: l(self.left, other.left),
            right: l(self.right, other.right),
        }
    }
    /// Distance from the centre to the outer outline along the ray at `phi` (rad from anterior).
    pub fn outer_radius(&self, phi: f64) -> f64 {
        let (a, b) = (self.depth / 2.0, self.width / 2.0);
        let (c, s) = (phi.cos(), phi.sin());
        1.0 / (c * c / (a * a) + s * s / (b * b)).sqrt()
    }
    /// Annulus thickness along the ray at `phi`.
    pub fn thickness(&self, phi: f64) -> f64 {
        let (c, s) = (phi.cos(), phi.sin());
        c * c * if c >= 0.0 { self.anterior } else { self.posterior }
            + s * s * if s >= 0.0 { self.right } else { self.left }
    }
    /// Distance from the centre to the annulus inner wall along the ray at `phi`.
    pub fn inner_radius(&self, phi: f64) -> f64 {
        self.outer_radius(phi) - self.thickness(phi)
    }
    /// Outward unit normal of the outer outline at the ray angle `phi`, as (x, z).
    pub fn outer_normal(&self, phi: f64) -> (f64, f64) {
        let r = self.outer_radius(phi);
        let (x, z) = (r * phi.cos(), r * phi.sin());
        let (a, b) = (self.depth / 2.0, self.width / 2.0);
        let (nx, nz) = (x / (a * a), z / (b * b));
        let n = (nx * nx + nz * nz).sqrt();
        (nx / n, nz / n)
    }
}

/// Endplate thickness at normalised radius `q` = r / R_outer: 0.6 mm at the centre, 1.0 mm at the rim.
pub fn endplate_thickness(q: f64) -> f64 {
    0.6 + 0.4 * q.clamp(0.0, 1.0)
}
