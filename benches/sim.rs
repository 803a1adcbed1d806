//! Criterion benchmarks of the simulation core (house style R20): the cost of each component
//! of the tendon vehicle's fast sub-step (servo, tendon and tail kinematics, Lighthill force,
//! pattern generator) and of its vehicle step (hull acceleration and its parts: cross-flow
//! and drag, Coriolis, kinematics and restoring), one whole fast sub-step, and whole
//! manoeuvres of both default vehicles, with the bare simulation beside the manoeuvre so that
//! the difference is the manoeuvre's bookkeeping. The real-time factor of each manoeuvre and
//! the time per fast sub-step and per vehicle step are also printed by `robosalmon bench`.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use robosalmon::config::{Model, VehicleConfig};
use robosalmon::maneuver::Maneuver;
use robosalmon::math::{Eta, Nu, Tau};
use robosalmon::model::tendon_vehicle::TendonFast;
use robosalmon::model::vehicle::{FastOut, Input, Vehicle};
use robosalmon::model::{lighthill, tail};
use robosalmon::sim::{simulate, state_rate};
use std::hint::black_box;

fn components(c: &mut Criterion) {
    let cfg = VehicleConfig::load("tendon", &[]).expect("tendon loads");
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    let dt = cfg.sim.dt_fast_s;
    let input = Input {
        throttle: 1.0,
        steer: 0.5,
        ..Input::default()
    };
    let nu = Nu::new(0.4, 0.01, 0.001, 0.001, 0.002, 0.1);
    let eta = Eta::new(1.0, 2.0, 0.01, 0.01, 0.02, 0.7);
    // A servo state in mid-stroke.
    let mut x = TendonFast::default();
    for k in 0..37 {
        let _ = v.fast_step(&mut x, &input, k as f64 * dt, &nu, dt);
    }
    let x0 = x;
    let s0 = x.servo;
    let mut g = c.benchmark_group("fast");
    g.bench_function("servo_step", |b| {
        b.iter(|| {
            let mut s = s0;
            black_box(v.servo.step(&mut s, black_box(0.3), black_box(0.05), dt))
        })
    });
    g.bench_function("tendon_and_tail_state", |b| {
        b.iter(|| black_box(v.tail_state(black_box(&s0))))
    });
    g.bench_function("dh_tail_uniform_bend", |b| {
        b.iter(|| {
            black_box(tail::uniform_bend_tip(
                &v.p.tail,
                v.root_x_m,
                black_box(0.4),
                black_box(1.5),
            ))
        })
    });
    g.bench_function("lighthill_force", |b| {
        b.iter(|| {
            black_box(lighthill::reactive_force_n(
                v.virtual_mass_kg_per_m,
                black_box(0.4),
                black_box(0.3),
                black_box(0.3),
                black_box(0.95),
            ))
        })
    });
    g.bench_function("pattern_command", |b| {
        b.iter(|| black_box(v.servo_command_rad(&input, black_box(12.345))))
    });
    let mut t = 0.0;
    g.bench_function("tendon_fast_substep", |b| {
        b.iter(|| {
            t += dt;
            let mut s = x0;
            black_box(v.fast_step(&mut s, &input, t, black_box(&nu), dt))
        })
    });
    g.finish();

    let mut g = c.benchmark_group("vehicle");
    let hull = &v.hull;
    g.bench_function("hull_acceleration", |b| {
        b.iter(|| black_box(hull.acceleration(black_box(&eta), black_box(&nu), &Tau::zeros())))
    });
    g.bench_function("hull_damping_cross_flow", |b| {
        b.iter(|| black_box(hull.damping_force(black_box(&nu))))
    });
    g.bench_function("hull_coriolis", |b| {
        b.iter(|| black_box(hull.coriolis_force(black_box(&nu))))
    });
    g.bench_function("kinematics_and_restoring", |b| {
        b.iter(|| {
            black_box((
                robosalmon::sim::kinematics(black_box(&eta), black_box(&nu)),
                hull.restoring(black_box(&eta)),
            ))
        })
    });
    let mut s12 = SVector::<f64, 12>::zeros();
    s12.fixed_rows_mut::<6>(0).copy_from(&eta);
    s12.fixed_rows_mut::<6>(6).copy_from(&nu);
    let avg = FastOut::default();
    g.bench_function("state_rate_one_rk4_stage", |b| {
        b.iter(|| black_box(state_rate(hull, black_box(&s12), &v.tau(&nu, &avg))))
    });
    g.finish();
}

fn maneuvers(c: &mut Criterion) {
    let mut g = c.benchmark_group("maneuver");
    g.sample_size(20);
    for name in ["tendon", "propeller"] {
        let mut cfg = VehicleConfig::load(name, &[]).expect("default vehicle loads");
        cfg.maneuvers.execute_phases = 1;
        for m in [Maneuver::Turn, Maneuver::Zigzag, Maneuver::Surge] {
            g.bench_function(format!("{name}_{}", m.name()), |b| {
                b.iter(|| black_box(cfg.run(m).expect("runs")))
            });
        }
    }
    // The bare 90 s simulation of the turn (no metrics): the manoeuvre's bookkeeping is the
    // difference from `tendon_turn` above.
    let cfg = VehicleConfig::load("tendon", &[]).expect("tendon loads");
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    g.bench_function("tendon_turn_bare_simulation", |b| {
        b.iter(|| {
            black_box(
                simulate(v.as_ref(), &cfg.sim, 90.0, |t, _, _| Input {
                    throttle: 1.0,
                    steer: if t < 30.0 { 0.0 } else { 1.0 },
                    ..Input::default()
                })
                .expect("runs"),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, components, maneuvers);
criterion_main!(benches);
