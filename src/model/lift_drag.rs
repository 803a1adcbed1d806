//! Lift and drag given in flow axes, turned into body axes: the one rotation shared by every
//! lifting surface of the project (the hull as a wing, the rudder, the stabilisers;
//! docs/model.md §5.4).
//!
//! With the flow angle α_f = atan2(w, u) (or atan2(v + x r, u) in the horizontal plane) the
//! drag acts against the surface's velocity through the water and the lift across it:
//!
//! ```text
//!   X = −q (C_D cos α_f − C_L sin α_f),   Y (or Z) = −q (C_D sin α_f + C_L cos α_f)
//! ```
//!
//! (MSS `forceLiftDrag.m`; Beard & McLain 2012, *Small Unmanned Aircraft*, eq. 4.19). A lift
//! across an oblique flow leans forward: at incidence a surface's axial force is its drag less
//! C_L sin α_f, not the whole drag along −x.

/// The body-axis force (axial, lateral) of a lift coefficient `lift` and a drag coefficient
/// `drag` at dynamic pressure × area `q_n` (N) in a flow at `flow_angle_rad` to the body x
/// axis (N, N).
#[inline]
#[must_use]
pub fn flow_to_body_n(q_n: f64, lift: f64, drag: f64, flow_angle_rad: f64) -> (f64, f64) {
    let (s, c) = flow_angle_rad.sin_cos();
    (-q_n * (drag * c - lift * s), -q_n * (drag * s + lift * c))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_force_is_a_drag_against_the_motion_and_a_lift_across_it() {
        // Whatever the angle: the component along the motion (cos α, sin α) is −q C_D and
        // the one across it −q C_L; at zero angle the drag is along −x.
        for a in [-1.2f64, -0.3, 0.0, 0.17, 0.42, 1.5] {
            let (x, y) = flow_to_body_n(2.0, 0.7, 0.15, a);
            let (s, c) = a.sin_cos();
            assert_relative_eq!(x * c + y * s, -2.0 * 0.15, epsilon = 1e-15);
            assert_relative_eq!(-x * s + y * c, -2.0 * 0.7, epsilon = 1e-15);
        }
        assert_eq!(flow_to_body_n(2.0, 0.0, 0.15, 0.0), (-0.3, -0.0));
    }
}
