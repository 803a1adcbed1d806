//! The hull's cross-flow strips as a structure of arrays, summed in lanes (docs/model.md §3.5;
//! MSS `crossFlowDrag.m`): the per-step part of the cross-flow drag of [`super::Hull`].

/// The cross-flow strips with their precomputed drag factors ½ ρ C_D,c h dx (kg/m), as a
/// structure of arrays in two groups: strips that act in sway and heave (the hull's round
/// sections) and strips that act sideways only (a flat tail section, whose depth is not its
/// width). Each group is padded with empty strips (k = 0) to a multiple of [`LANES`], so the
/// sums run in independent lanes that the compiler can vectorise (the same strips, the sum
/// taken in another order: round-off only).
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct DragStrips {
    both_x_m: Vec<f64>,
    both_k_kg_per_m: Vec<f64>,
    sway_x_m: Vec<f64>,
    sway_k_kg_per_m: Vec<f64>,
}

/// Lanes of the cross-flow sums.
const LANES: usize = 4;

impl DragStrips {
    pub(super) fn push(&mut self, x_m: f64, k_kg_per_m: f64, heave: bool) {
        let (x, k) = if heave {
            (&mut self.both_x_m, &mut self.both_k_kg_per_m)
        } else {
            (&mut self.sway_x_m, &mut self.sway_k_kg_per_m)
        };
        x.push(x_m);
        k.push(k_kg_per_m);
    }

    pub(super) fn pad(&mut self) {
        for (x, k) in [
            (&mut self.both_x_m, &mut self.both_k_kg_per_m),
            (&mut self.sway_x_m, &mut self.sway_k_kg_per_m),
        ] {
            while x.len() % LANES != 0 {
                x.push(0.0);
                k.push(0.0);
            }
        }
    }

    /// Cross-flow forces (Y, Z, M, N) for sway v, heave w, pitch rate q and yaw rate r: each
    /// strip at x sees v + x r and w − x q and gives −k |·|(·) (MSS `crossFlowDrag.m`).
    #[inline]
    pub(super) fn forces(&self, v: f64, w: f64, q: f64, r: f64) -> (f64, f64, f64, f64) {
        let (mut y, mut z, mut m, mut n) =
            ([0.0f64; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for (xs, ks) in self
            .both_x_m
            .chunks_exact(LANES)
            .zip(self.both_k_kg_per_m.chunks_exact(LANES))
        {
            for l in 0..LANES {
                let vy = v + xs[l] * r;
                let vz = w - xs[l] * q;
                let fy = -ks[l] * vy.abs() * vy;
                let fz = -ks[l] * vz.abs() * vz;
                y[l] += fy;
                z[l] += fz;
                n[l] += xs[l] * fy;
                m[l] -= xs[l] * fz;
            }
        }
        for (xs, ks) in self
            .sway_x_m
            .chunks_exact(LANES)
            .zip(self.sway_k_kg_per_m.chunks_exact(LANES))
        {
            for l in 0..LANES {
                let vy = v + xs[l] * r;
                let fy = -ks[l] * vy.abs() * vy;
                y[l] += fy;
                n[l] += xs[l] * fy;
            }
        }
        let sum = |a: [f64; LANES]| (a[0] + a[1]) + (a[2] + a[3]);
        (sum(y), sum(z), sum(m), sum(n))
    }
}
