//! Shape descriptors measured on the sampled model (Kleinstreuer and Li 2006; Salman 2019),
//! on the outer wall, from the rings (which lie exactly on the loft).

use crate::model::Model;
use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Descriptors {
    /// Largest sac diameter, mm, and where (arc length).
    pub d_max: f64,
    pub s_d_max: f64,
    /// Proximal and distal neck diameters (at inlet and outlet), mm.
    pub d_pn: f64,
    pub d_dn: f64,
    /// Dilated length: the arc-length extent, around the widest ring, over which the diameter
    /// exceeds the neck diameter on that side (proximal before it, distal after it) by more
    /// than `DILATION_ONSET` of it, with the crossings interpolated linearly between rings.
    pub l_aaa: f64,
    /// Distances from the undilated axis (the line through the inlet and outlet centres) to
    /// the nearest (posterior) and farthest (anterior) outer wall at the widest section.
    pub r_posterior: f64,
    pub r_anterior: f64,
    /// beta = r / R (asymmetry), gamma = D_max / L_AAA (aspect), chi = D_max / D_pn (dilation).
    pub beta: f64,
    pub gamma: f64,
    pub chi: f64,
}

/// Relative excess over the neck diameter at which the sac is taken to begin. Measured
/// profiles never have perfectly flat necks, so "any dilation at all" would make every
/// patient's L_AAA the whole model; 1% of the neck diameter (0.2 mm on a 20 mm neck) is at
/// the level of segmentation noise. On AneuPy's idealized shape, whose shoulders leave the neck
/// with zero slope, it shortens L_AAA by about 2 mm against the distance between the stations
/// where the ramp starts.
pub const DILATION_ONSET: f64 = 0.01;

pub fn descriptors(model: &Model) -> Descriptors {
    let b = model.stack().boundaries().len() - 1;
    let n = model.segments();
    // A ring's diameter: twice the radius of a circle; the largest caliper through the centre
    // (radius plus the radius opposite) of another section, as a clinician measures D_max.
    let d: Vec<f64> = (0..model.rings().len())
        .map(|k| {
            if model.is_round() {
                2.0 * model.radius(k, b, 0)
            } else {
                (0..n).map(|j| model.radius(k, b, j) + opposite(model, k, b, j)).fold(0.0, f64::max)
            }
        })
        .collect();
    let s = model.rings();
    let last = d.len() - 1;
    let (kmax, d_max) = d.iter().copied().enumerate().fold((0, f64::MIN), |a, (k, v)| if v > a.1 { (k, v) } else { a });
    let (d_pn, d_dn) = (d[0], d[last]);
    let dilated = |k: usize, neck: f64| d[k] > neck * (1.0 + DILATION_ONSET);
    let mut lo = s[kmax];
    let mut k = kmax;
    while k > 0 && dilated(k, d_pn) {
        k -= 1;
    }
    if k < kmax && !dilated(k, d_pn) {
        lo = s[k] + (s[k + 1] - s[k]) * (d_pn * (1.0 + DILATION_ONSET) - d[k]) / (d[k + 1] - d[k]);
    } else if dilated(k, d_pn) {
        lo = s[k];
    }
    let mut hi = s[kmax];
    let mut k = kmax;
    while k < last && dilated(k, d_dn) {
        k += 1;
    }
    if k > kmax && !dilated(k, d_dn) {
        hi = s[k - 1] + (s[k] - s[k - 1]) * (d[k - 1] - d_dn * (1.0 + DILATION_ONSET)) / (d[k - 1] - d[k]);
    } else if dilated(k, d_dn) {
        hi = s[k];
    }
    let l_aaa = hi - lo;

    // Undilated axis through the inlet and outlet section centres.
    let centre = |k: usize| {
        let f = &model.frames()[k];
        let c = model.ring_centers()[k];
        f.origin + c.x * f.normal + c.y * f.binormal
    };
    let (a0, a1) = (centre(0), centre(last));
    let f = &model.frames()[kmax];
    let plane_n = f.normal.cross(f.binormal);
    let c = centre(kmax);
    let dir = a1 - a0;
    let denom = dir.dot(plane_n);
    let axis_point: DVec3 = if denom.abs() > 1e-12 { a0 + dir * ((c - a0).dot(plane_n) / denom) } else { a0 };
    let e = (c - axis_point) - plane_n * (c - axis_point).dot(plane_n);
    let (r_post, r_ant) = if model.is_round() {
        let r = 0.5 * d_max;
        ((r - e.length()).max(0.0), r + e.length())
    } else {
        along_offset(model, kmax, b, axis_point, e)
    };
    Descriptors {
        d_max,
        s_d_max: s[kmax],
        d_pn,
        d_dn,
        l_aaa,
        r_posterior: r_post,
        r_anterior: r_ant,
        beta: r_post / r_ant,
        gamma: if l_aaa > 0.0 { d_max / l_aaa } else { f64::INFINITY },
        chi: d_max / d_pn,
    }
}

/// The radius opposite angle j (at j + n / 2, interpolated when n is odd).
fn opposite(model: &Model, k: usize, b: usize, j: usize) -> f64 {
    let n = model.segments();
    if n % 2 == 0 {
        model.radius(k, b, j + n / 2)
    } else {
        0.5 * (model.radius(k, b, j + n / 2) + model.radius(k, b, j + n / 2 + 1))
    }
}

/// Posterior and anterior distances of a non-circular section: from the axis point, along the
/// direction of the sac's offset from the axis (the frame's normal when there is none), to
/// where that line leaves the ring polygon on either side (0 behind when the axis lies
/// outside the section).
fn along_offset(model: &Model, k: usize, b: usize, axis: DVec3, e: DVec3) -> (f64, f64) {
    let f = &model.frames()[k];
    let dir = if e.length() > 1e-12 { e / e.length() } else { f.normal };
    let to_plane = |p: DVec3| glam::DVec2::new((p - f.origin).dot(f.normal), (p - f.origin).dot(f.binormal));
    let o = to_plane(axis);
    let u = glam::DVec2::new(dir.dot(f.normal), dir.dot(f.binormal)).normalize();
    let n = model.segments();
    let pt = |j: usize| {
        let a = std::f64::consts::TAU * (j % n) as f64 / n as f64;
        model.ring_centers()[k] + model.radius(k, b, j) * glam::DVec2::new(a.cos(), a.sin())
    };
    let (mut behind, mut ahead) = (0.0f64, 0.0f64);
    for j in 0..n {
        let (p, q) = (pt(j), pt(j + 1));
        let d = q - p;
        let den = u.perp_dot(d);
        if den == 0.0 {
            continue;
        }
        // o + t u = p + w d: t = (p - o) x d / (u x d), w = (p - o) x u / (u x d).
        let t = (p - o).perp_dot(d) / den;
        let w = (p - o).perp_dot(u) / den;
        if (0.0..=1.0).contains(&w) {
            if t >= 0.0 {
                ahead = ahead.max(t);
            } else {
                behind = behind.max(-t);
            }
        }
    }
    (behind, ahead)
}
