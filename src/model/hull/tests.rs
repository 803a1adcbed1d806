//! Unit tests of the hull: known answers and invariants.
use super::*;
use approx::assert_relative_eq;

pub(crate) fn baseline() -> HullParams {
    HullParams {
        semi_major_m: 0.30,
        semi_minor_m: 0.075,
        mass_kg: None,
        ballast_kg: 0.0,
        cg_below_cb_m: 0.01,
        pitch_yaw_inertia_factor: 1.3,
        added_mass_factor: 1.0,
        roll_added_inertia_ratio: 0.3,
        surge_drag_coefficient: 0.15,
        cross_flow_drag_coefficient: 0.7,
        roll_damping_ratio: 0.3,
        pitch_damping_ratio: 0.8,
        added_mass_coriolis: AddedMassCoriolis::Full,
        munk_moment_factor: 1.0,
        body_lift_coefficient: 0.0,
        body_lift_centre_m: 0.0,
        cross_flow_section: CrossFlowSection::Spheroid,
        cross_flow_rule: CrossFlowRule::Midpoint,
        cross_flow_in_heave: true,
        axial_drag_form: AxialDragForm::Axial,
        lift_drag_planform_factor: None,
        lift_drag_oswald_efficiency: None,
        linear_damping_surge_time_s: None,
        linear_damping_sway_time_s: None,
        linear_damping_heave_time_s: None,
        linear_damping_yaw_time_s: None,
        linear_damping_fade_s_per_m: None,
    }
}

#[test]
fn lamb_k_factors_match_the_classic_table() {
    // docs/model.md §3.3 table (4 decimals, so 1e-4 absolute).
    for (ratio, k1, k2, kp) in [
        (2.0, 0.2100, 0.7042, 0.2394),
        (4.0, 0.0816, 0.8598, 0.6079),
        (5.0, 0.0591, 0.8943, 0.6999),
        (10.0, 0.0207, 0.9602, 0.8835),
    ] {
        let (a, b, c) = lamb_k_factors(1.0, 1.0 / ratio);
        assert_relative_eq!(a, k1, epsilon = 1e-4);
        assert_relative_eq!(b, k2, epsilon = 1e-4);
        assert_relative_eq!(c, kp, epsilon = 1e-4);
    }
}

#[test]
fn baseline_added_masses_match_model_reference() {
    let h = Hull::build(
        &baseline(),
        &Environment {
            water_density_kg_m3: 1000.0,
        },
        &[],
        &[],
    )
    .unwrap();
    // docs/model.md §3.3: X_u̇ = −0.576 kg, Y_v̇ = −6.08 kg, N_ṙ = −0.0822 kg·m² (3 digits).
    assert_relative_eq!(h.M_a[(0, 0)], 0.576, max_relative = 2e-3);
    assert_relative_eq!(h.M_a[(1, 1)], 6.077, max_relative = 2e-3);
    assert_relative_eq!(h.M_a[(5, 5)], 0.08219, max_relative = 2e-3);
}

#[test]
fn coriolis_matrix_is_skew_symmetric_with_no_power() {
    let env = Environment {
        water_density_kg_m3: 1000.0,
    };
    let tail = [Strip {
        x_m: -0.4,
        depth_m: 0.08,
        length_m: 0.2,
        added_mass_factor: 1.0,
    }];
    for mode in [AddedMassCoriolis::Full, AddedMassCoriolis::MssReduced] {
        let mut p = baseline();
        p.added_mass_coriolis = mode;
        let h = Hull::build(&p, &env, &tail, &[]).unwrap();
        for k in 0..50 {
            let x = k as f64;
            let nu = Nu::new(
                (0.3 * x).sin(),
                (1.1 * x).cos(),
                0.2 * (0.7 * x).sin(),
                (2.3 * x).cos(),
                (0.5 * x).sin(),
                (1.7 * x).cos(),
            );
            let c = h.coriolis_matrix(&nu);
            // Round-off: entries O(10), products O(10): 1e-12 absolute.
            assert_relative_eq!(c + c.transpose(), Matrix6::zeros(), epsilon = 1e-12);
            assert_relative_eq!(nu.dot(&(c * nu)), 0.0, epsilon = 1e-12);
            // The matrix-free product used on the hot path is the same C(ν)ν.
            assert_relative_eq!(h.coriolis_force(&nu), c * nu, epsilon = 1e-12);
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let env = Environment {
        water_density_kg_m3: 1000.0,
    };
    let tail = [Strip {
        x_m: -0.45,
        depth_m: 0.1,
        length_m: 0.3,
        added_mass_factor: 1.0,
    }];
    let h = Hull::build(&baseline(), &env, &tail, &[]).unwrap();
    assert_relative_eq!(h.M, h.M.transpose(), epsilon = 1e-15);
    let eig = h.M.symmetric_eigenvalues();
    assert!(eig.iter().all(|&e| e > 0.0), "eigenvalues {eig}");
    // The aft appendage couples sway and yaw: Y_ṙ = N_v̇ < 0 in M_A convention here.
    assert!(h.M_a[(1, 5)] < 0.0);
}

#[test]
fn damping_dissipates_and_restoring_is_zero_upright() {
    let env = Environment {
        water_density_kg_m3: 1000.0,
    };
    let h = Hull::build(&baseline(), &env, &[], &[]).unwrap();
    let nu = Nu::new(0.3, -0.1, 0.05, 0.2, -0.1, 0.4);
    assert!(h.damping_force(&nu).dot(&nu) < 0.0);
    let g = h.restoring(&Eta::zeros());
    // The mass is derived from the displaced water: W = B to round-off.
    assert_relative_eq!(g, Tau::zeros(), epsilon = 1e-12);
}

#[test]
fn body_lift_opposes_sideslip_acts_aft_and_takes_back_part_of_the_munk_moment() {
    // Prestero's form at this hull's values (docs/model.md §3.5a): c_ydβ = 0.69, d = 0.15 m,
    // x_cp = −0.09 m: Y_uvl = −½ρd²c = −7.76 kg/m, N_uvl = x_cp Y_uvl = +0.70 kg.
    let k = body_lift_constant_kg_per_m(1000.0, 0.15, 0.69);
    assert_relative_eq!(k, 7.7625, max_relative = 1e-12);
    let (u, v, w) = (0.5, 0.05, -0.03);
    let t = body_lift_force(k, -0.09, &Nu::new(u, v, w, 0.0, 0.0, 0.0));
    assert_relative_eq!(t[1], -k * u * v, max_relative = 1e-12);
    assert_relative_eq!(t[5], -0.09 * t[1], max_relative = 1e-12);
    assert_relative_eq!(t[4], 0.09 * t[2], max_relative = 1e-12);
    // The force opposes the sideslip and heave (it takes power out of v and w) ...
    assert!(t[1] * v < 0.0 && t[2] * w < 0.0);
    // ... linear in the small angle, none without it ...
    let t2 = body_lift_force(k, -0.09, &Nu::new(u, 2.0 * v, 0.0, 0.0, 0.0, 0.0));
    assert_relative_eq!(t2[1], 2.0 * t[1], max_relative = 1e-12);
    assert_eq!(
        body_lift_force(k, -0.09, &Nu::new(u, 0.0, 0.0, 0.1, 0.1, 0.1)),
        Tau::zeros()
    );
    // ... and its yaw moment has the opposite sign of the (destabilising) Munk moment.
    let mut p = baseline();
    p.body_lift_coefficient = 0.69;
    p.body_lift_centre_m = -0.09;
    let env = Environment {
        water_density_kg_m3: 1000.0,
    };
    let h = Hull::build(&p, &env, &[], &[]).unwrap();
    let nu = Nu::new(u, v, 0.0, 0.0, 0.0, 0.0);
    let munk = munk_moment(&h.M_a, &nu);
    assert!(munk.z * h.lift_force(&nu)[5] < 0.0);
    // For L/D = 4 the lift removes ≈ 13 % of the Munk moment (0.70 kg against 5.50 kg).
    assert_relative_eq!(-h.lift_force(&nu)[5] / munk.z, 0.127, epsilon = 0.005);
}

#[test]
fn the_munk_factor_scales_the_ideal_moment_and_leaves_c_a_skew_symmetric() {
    // With ν = (u, v, 0, 0, 0, 0) the yaw row of −C(ν)ν is the Munk moment
    // −(m₂₂ − m₁₁) u v (the rigid-body part cancels); a factor k keeps k of it.
    let env = Environment {
        water_density_kg_m3: 1000.0,
    };
    let nu = Nu::new(0.4, -0.06, 0.0, 0.0, 0.0, 0.0);
    for k in [1.0, 0.8] {
        let mut p = baseline();
        p.munk_moment_factor = k;
        let h = Hull::build(&p, &env, &[], &[]).unwrap();
        let ideal = -(h.M_a[(1, 1)] - h.M_a[(0, 0)]) * nu[0] * nu[1];
        assert_relative_eq!(munk_moment(&h.M_a, &nu).z, ideal, max_relative = 1e-12);
        let yaw = -h.coriolis_force(&nu)[5] + h.lift_force(&nu)[5];
        assert_relative_eq!(yaw, k * ideal, max_relative = 1e-12);
        // C itself is untouched, so it still does no work.
        let c = h.coriolis_matrix(&nu);
        assert_relative_eq!(nu.dot(&(c * nu)), 0.0, epsilon = 1e-12);
    }
}

#[test]
fn parts_redistribute_the_mass_budget_into_yaw_inertia() {
    // A uniform spheroid with no parts: (1/5) m (a² + b²); a part of mass m₁ at x₁ and
    // length l replaces m₁ of the uniform mass by m₁ (x₁² + l²/12).
    let (m, a, b) = (7.069, 0.30, 0.075);
    let uniform = 0.2 * m * (a * a + b * b);
    assert_relative_eq!(
        pitch_yaw_inertia_kg_m2(m, a, b, 1.0, &[]),
        uniform,
        max_relative = 1e-15
    );
    let tail = PartMass {
        mass_kg: 0.3,
        x_m: -0.40,
        length_m: 0.26,
    };
    let expected = 0.2 * (m - 0.3) * (a * a + b * b) + 0.3 * (0.16 + 0.26 * 0.26 / 12.0);
    assert_relative_eq!(
        pitch_yaw_inertia_kg_m2(m, a, b, 1.0, &[tail]),
        expected,
        max_relative = 1e-12
    );
    // A part at the radius of gyration of the uniform spheroid changes nothing.
    let neutral = PartMass {
        mass_kg: 0.5,
        x_m: (0.2 * (a * a + b * b)).sqrt(),
        length_m: 0.0,
    };
    assert_relative_eq!(
        pitch_yaw_inertia_kg_m2(m, a, b, 1.0, &[neutral]),
        uniform,
        max_relative = 1e-12
    );
    // Parts heavier than the vehicle are refused, naming the mass.
    let env = Environment {
        water_density_kg_m3: 1000.0,
    };
    let heavy = PartMass {
        mass_kg: 8.0,
        x_m: 0.0,
        length_m: 0.0,
    };
    let e = Hull::build(&baseline(), &env, &[], &[heavy]).unwrap_err();
    assert_eq!(e.key, "hull.mass_kg");
}
