//! Known answers of docs/model.md §2.4.5 (computed independently of this code, by direct
//! quadrature of the same kinematics): the cycle-mean Lighthill thrust of the baseline tail
//! (s = 0.12 m, β = 1, 1 Hz pure ±45° arm motion, r = 20 mm, b_t = 25 mm, 10 × 25 mm links,
//! 80 mm fin) at forward speed U, with the kinematics of `tendon.rs` and `tail.rs`.

use approx::assert_relative_eq;
use robosalmon::model::lighthill::{reactive_force_n, virtual_mass_kg_per_m};
use robosalmon::model::tail::{uniform_bend_tip, TailParams};
use robosalmon::model::tendon::{
    bend_per_arm_angle, displacement_m, half_joint_cos, total_bend_rad,
};

fn mean_thrust(u: f64) -> f64 {
    let tail = TailParams {
        joints: 10,
        link_length_m: 0.025,
        fin_chord_m: 0.08,
        fin_span_m: 0.12,
        mass_kg: 0.3,
        fin_thickness_m: 0.003,
        fin_density_kg_m3: 1100.0,
        root_depth_m: 0.08,
        peduncle_depth_m: 0.04,
        section_added_mass_factor: 1.0,
        cross_flow_drag_coefficient: 1.2,
    };
    let m = virtual_mass_kg_per_m(1000.0, 0.12, 1.0);
    let w = 2.0 * std::f64::consts::PI;
    let n = 4000;
    (0..n)
        .map(|k| {
            let t = (k as f64 + 0.5) / n as f64;
            let (phi, phid) = (
                45f64.to_radians() * (w * t).sin(),
                45f64.to_radians() * w * (w * t).cos(),
            );
            let bend = total_bend_rad(displacement_m(0.02, phi), 0.025, 10);
            let rate = bend_per_arm_angle(0.02, 0.025, phi.cos(), half_joint_cos(bend, 10)) * phid;
            let tip = uniform_bend_tip(&tail, -0.3, bend, rate);
            reactive_force_n(m, u + tip.vx_m_s, tip.vy_m_s, tip.sin_angle, tip.cos_angle)[0]
        })
        .sum::<f64>()
        / n as f64
}

#[test]
fn mean_tail_thrust_matches_the_reference_script() {
    // tail2.py uses the small-angle bend ΔL/b_t and midpoint differencing; the chord form here
    // differs by O(Θ³/n²), so 1 %.
    for (u, reference) in [(0.0, 1.765), (0.2, 1.734), (0.5, 1.571), (1.0, 0.989)] {
        assert_relative_eq!(mean_thrust(u), reference, max_relative = 0.01);
    }
}

#[test]
fn thrust_falls_with_speed_and_turns_negative() {
    // docs/model.md §2.4.5: P̄ turns negative just above 1.5 m/s.
    assert!(mean_thrust(0.0) > mean_thrust(0.5));
    assert!(mean_thrust(0.5) > mean_thrust(1.0));
    assert!(mean_thrust(3.0) < 0.0);
}
