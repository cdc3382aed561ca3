//! Touchdown prediction and the reachable footprint.
//!
//! A straight glide on air heading ψ from position P at altitude h to the ground, in
//! [`PREDICTION_STEPS`] equal altitude steps (midpoint rule): at the step's middle altitude
//! h_m the glide gives V_h, V_z ([`GlidePerformance::at`]) and the wind w ([`WindBelow::at`]);
//! the step takes Δt = Δh / V_z (thesis eq. 3.8) and moves V_h·Δt along ψ plus w·Δt. The
//! touchdown is P + A·[cos ψ, sin ψ] + D with the air distance A = ΣV_h·Δt and the wind
//! drift D = Σw·Δt: neither depends on ψ, so one integration serves every heading
//! ([`Footprint::from_glide`]), and the footprint of straight glides is the circle of
//! radius A about P + D. It leaves out the time to turn onto each heading (it is the
//! reach once on the heading).

use crate::guidance::landing::{GlidePerformance, WindBelow};

/// Altitude steps of one prediction (bounded work: one glide and one wind evaluation each).
pub const PREDICTION_STEPS: usize = 32;
/// Headings of the footprint, every 360°/K from North.
pub const FOOTPRINT_HEADINGS: usize = 16;

/// A predicted straight glide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    /// \[m\] [North, East] touchdown point.
    pub touchdown_ne_m: [f32; 2],
    /// \[s\] time to go to the ground.
    pub time_to_go_s: f32,
    /// \[m\] air distance A flown.
    pub air_distance_m: f32,
    /// \[m\] [North, East] wind drift D over the glide.
    pub drift_ne_m: [f32; 2],
}

/// One integration step `i` of [`PREDICTION_STEPS`] from `altitude_m` down:
/// (V_h·Δt, w·Δt, Δt).
pub(crate) fn glide_step(
    glide: &GlidePerformance,
    wind: &WindBelow,
    altitude_m: f32,
    i: usize,
) -> (f32, [f32; 2], f32) {
    let dh = altitude_m / PREDICTION_STEPS as f32;
    let h_mid = altitude_m - (i as f32 + 0.5) * dh;
    let g = glide.at(h_mid);
    // The sink over the ground: through the air plus the vertical gust (down positive),
    // at least half the air's (a strong updraft does not stop the descent in the model).
    let sink = (g.sink_rate_mps + wind.down_at(h_mid)).max(0.5 * g.sink_rate_mps);
    let dt = dh / sink;
    let w = wind.at(h_mid);
    (g.airspeed_horizontal_mps * dt, [w[0] * dt, w[1] * dt], dt)
}

/// The straight glide on air heading `heading_rad` from `from_ne_m` at `altitude_m` (≥ 0;
/// 0 gives the start point) to the ground: [`PREDICTION_STEPS`] evaluations. NaN when the
/// glide is not valid.
#[must_use]
pub fn predict_touchdown(
    glide: &GlidePerformance,
    wind: &WindBelow,
    from_ne_m: [f32; 2],
    altitude_m: f32,
    heading_rad: f32,
) -> Touchdown {
    let h = altitude_m.max(0.0);
    let (mut a, mut d, mut t) = (0.0, [0.0_f32; 2], 0.0);
    for i in 0..PREDICTION_STEPS {
        let (da, dd, dt) = glide_step(glide, wind, h, i);
        a += da;
        d[0] += dd[0];
        d[1] += dd[1];
        t += dt;
    }
    touchdown_from(from_ne_m, a, d, t, heading_rad)
}

/// The touchdown of heading `heading_rad` from the integrals A, D, t.
pub(crate) fn touchdown_from(from_ne_m: [f32; 2], a: f32, d: [f32; 2], t: f32, heading_rad: f32) -> Touchdown {
    let (s, c) = libm::sincosf(heading_rad);
    Touchdown {
        touchdown_ne_m: [from_ne_m[0] + a * c + d[0], from_ne_m[1] + a * s + d[1]],
        time_to_go_s: t,
        air_distance_m: a,
        drift_ne_m: d,
    }
}

/// The reachable footprint: the touchdowns of [`FOOTPRINT_HEADINGS`] headings, a polygon
/// (counter-clockwise order does not matter to its tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// \[m\] [North, East] touchdown of heading k·360°/K.
    pub points_ne_m: [[f32; 2]; FOOTPRINT_HEADINGS],
    /// \[m\] [North, East] touchdown with no airspeed (start + wind drift), inside it.
    pub drift_point_ne_m: [f32; 2],
}

impl Footprint {
    /// The footprint from the integrals of one prediction (K `sincosf`, no glide
    /// evaluation).
    #[must_use]
    pub fn from_glide(from_ne_m: [f32; 2], air_distance_m: f32, drift_ne_m: [f32; 2]) -> Self {
        let mut points_ne_m = [[0.0; 2]; FOOTPRINT_HEADINGS];
        for (k, p) in points_ne_m.iter_mut().enumerate() {
            let psi = core::f32::consts::TAU * k as f32 / FOOTPRINT_HEADINGS as f32;
            *p = touchdown_from(from_ne_m, air_distance_m, drift_ne_m, 0.0, psi).touchdown_ne_m;
        }
        Self {
            points_ne_m,
            drift_point_ne_m: [from_ne_m[0] + drift_ne_m[0], from_ne_m[1] + drift_ne_m[1]],
        }
    }

    /// `point_ne_m` is inside the polygon (crossing-number test; on an edge counts either
    /// way).
    #[must_use]
    pub fn contains(&self, point_ne_m: [f32; 2]) -> bool {
        let [x, y] = point_ne_m;
        let mut inside = false;
        let pts = &self.points_ne_m;
        let mut j = FOOTPRINT_HEADINGS - 1;
        for i in 0..FOOTPRINT_HEADINGS {
            let ([xi, yi], [xj, yj]) = (pts[i], pts[j]);
            if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
                inside = !inside;
            }
            j = i;
        }
        inside
    }

    /// The reachable point nearest `target_ne_m`: the target itself when inside, else the
    /// nearest point of the boundary (on an edge between adjacent headings).
    #[must_use]
    pub fn nearest_reachable(&self, target_ne_m: [f32; 2]) -> [f32; 2] {
        if self.contains(target_ne_m) {
            return target_ne_m;
        }
        let pts = &self.points_ne_m;
        let mut best = pts[0];
        let mut best_d2 = f32::INFINITY;
        for i in 0..FOOTPRINT_HEADINGS {
            let (a, b) = (pts[i], pts[(i + 1) % FOOTPRINT_HEADINGS]);
            let ab = [b[0] - a[0], b[1] - a[1]];
            let at = [target_ne_m[0] - a[0], target_ne_m[1] - a[1]];
            let l2 = ab[0] * ab[0] + ab[1] * ab[1];
            let u = if l2 > 0.0 {
                ((at[0] * ab[0] + at[1] * ab[1]) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = [a[0] + u * ab[0], a[1] + u * ab[1]];
            let (dn, de) = (q[0] - target_ne_m[0], q[1] - target_ne_m[1]);
            let d2 = dn * dn + de * de;
            if d2 < best_d2 {
                best_d2 = d2;
                best = q;
            }
        }
        best
    }
}
