//! The work-sharing of the simulation core changes no answer (issue 16): a run continued from
//! a copy of a shorter one is the run from rest, to the bit, even under a control with a
//! state of its own; the phase-averaged turn and zig-zag, which branch every execute phase
//! from one shared approach, give the mean of the phases run from rest one by one, to the bit;
//! and the evaluator's answers do not depend on its thread count when the phases of a design
//! run as separate tasks.

use robosalmon::config::{Model, VehicleConfig};
use robosalmon::maneuver::{
    execute_delays_s, turning_circle, turning_circle_once, zigzag, zigzag_once, TurnSettings,
    ZigzagSettings,
};
use robosalmon::math::{Eta, Nu};
use robosalmon::model::vehicle::Input;
use robosalmon::sim::{simulate, Run};

/// A control with a state: straight for 10 s, then a steer set by the running sum of the yaw
/// rate it has seen since the start.
fn stateful() -> impl FnMut(f64, &Eta, &Nu) -> Input {
    let mut sum = 0.0;
    move |t, _, nu| {
        sum += nu[5];
        Input {
            throttle: 1.0,
            steer: if t < 10.0 {
                0.0
            } else {
                (0.5 - 0.01 * sum).clamp(-1.0, 1.0)
            },
            ..Input::default()
        }
    }
}

#[test]
fn a_branch_from_a_shared_run_is_the_run_from_rest_to_the_bit() {
    let cfg = VehicleConfig::load("tendon", &[]).expect("tendon loads");
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    let whole = simulate(v.as_ref(), &cfg.sim, 20.0, stateful()).expect("runs");
    let mut c = stateful();
    let mut run = Run::start(v.as_ref(), &cfg.sim, 10.0, &mut c).expect("starts");
    run.advance(10.0, &mut c).expect("runs");
    let branched = run.branch(20.0, &mut stateful()).expect("runs");
    assert_eq!(branched, whole);
    // The shared run itself is untouched by the branch, and continuing it gives the same.
    let mut c2 = stateful();
    let mut again = Run::start(v.as_ref(), &cfg.sim, 20.0, &mut c2).expect("starts");
    again.advance(10.0, &mut c2).expect("runs");
    again.advance(20.0, &mut c2).expect("runs");
    assert_eq!(again.trajectory(), &whole);
}

#[test]
fn phases_branched_from_one_approach_give_the_mean_of_the_phases_run_from_rest() {
    let cfg = VehicleConfig::load("tendon", &[]).expect("tendon loads");
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    let v = v.as_ref();
    let sim = cfg.sim;
    let phases = 3;
    let delays = execute_delays_s(v, phases);
    let t = TurnSettings {
        duration_s: 70.0,
        ..cfg.maneuvers.turn
    };
    let (shared, _) = turning_circle(v, &sim, &t, phases).expect("turns");
    let once: Vec<_> = delays
        .iter()
        .map(|d| {
            let s = TurnSettings {
                approach_s: t.approach_s + d,
                duration_s: t.duration_s + d,
                max_duration_s: t.max_duration_s + d,
                ..t
            };
            turning_circle_once(v, &sim, &s).expect("turns").0
        })
        .collect();
    let mean = |f: fn(&robosalmon::maneuver::TurnMetrics) -> f64| {
        once.iter().map(f).sum::<f64>() / once.len() as f64
    };
    for (a, b) in [
        (
            shared.steady_turn_radius_m,
            mean(|m| m.steady_turn_radius_m),
        ),
        (shared.advance_m, mean(|m| m.advance_m)),
        (shared.tactical_diameter_m, mean(|m| m.tactical_diameter_m)),
        (
            shared.steady_turn_speed_m_s,
            mean(|m| m.steady_turn_speed_m_s),
        ),
    ] {
        assert_eq!(a.to_bits(), b.to_bits(), "{a} against {b}");
    }

    let z = ZigzagSettings {
        duration_s: 60.0,
        ..cfg.maneuvers.zigzag
    };
    let (shared, _) = zigzag(v, &sim, &z, phases).expect("zig-zags");
    let once: Vec<_> = delays
        .iter()
        .map(|d| {
            let s = ZigzagSettings {
                approach_s: z.approach_s + d,
                duration_s: z.duration_s + d,
                ..z
            };
            zigzag_once(v, &sim, &s).expect("zig-zags").0
        })
        .collect();
    let first = once.iter().map(|m| m.first_overshoot_deg).sum::<f64>() / once.len() as f64;
    let period = once.iter().map(|m| m.period_s).sum::<f64>() / once.len() as f64;
    assert_eq!(shared.first_overshoot_deg.to_bits(), first.to_bits());
    assert_eq!(shared.period_s.to_bits(), period.to_bits());
}

#[test]
fn phases_run_as_tasks_of_a_pool_give_the_answers_of_one_thread() {
    // Inside a rayon pool the phases of one design are separate tasks; the metrics must be
    // those of the sequential run on the calling thread, to the bit.
    let cfg = VehicleConfig::load("tendon", &[]).expect("tendon loads");
    let serial = cfg
        .run(robosalmon::maneuver::Maneuver::Turn)
        .expect("turns")
        .0;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let pooled = pool
        .install(|| cfg.run(robosalmon::maneuver::Maneuver::Turn))
        .expect("turns")
        .0;
    assert_eq!(format!("{serial:?}"), format!("{pooled:?}"));
}
