//! Criterion benchmarks of the simulation core (house style R20): one fast sub-step of each
//! propulsor, one hull acceleration, and whole manoeuvres of both default vehicles. The
//! real-time factor of each manoeuvre is also printed by `robosalmon bench`.

use criterion::{criterion_group, criterion_main, Criterion};
use robosalmon::config::{Model, VehicleConfig};
use robosalmon::maneuver::Maneuver;
use robosalmon::math::{Eta, Nu, Tau};
use robosalmon::model::vehicle::{Input, Vehicle};
use std::hint::black_box;

fn model(c: &mut Criterion) {
    let cfg = VehicleConfig::load("tendon", &[]).expect("tendon loads");
    let Model::Tendon(v) = &cfg.model else {
        unreachable!()
    };
    let input = Input {
        throttle: 1.0,
        steer: 0.5,
        ..Input::default()
    };
    let nu = Nu::new(0.4, 0.01, 0.0, 0.0, 0.0, 0.1);
    let mut x = Default::default();
    let mut t = 0.0;
    c.bench_function("model/tendon_fast_step", |b| {
        b.iter(|| {
            t += 5e-3;
            black_box(v.fast_step(&mut x, &input, t, black_box(&nu), 5e-3))
        })
    });
    c.bench_function("model/hull_acceleration", |b| {
        b.iter(|| {
            black_box(
                v.hull
                    .acceleration(&Eta::zeros(), black_box(&nu), &Tau::zeros()),
            )
        })
    });
}

fn maneuvers(c: &mut Criterion) {
    let mut g = c.benchmark_group("maneuver");
    g.sample_size(20);
    for name in ["tendon", "propeller"] {
        let cfg = VehicleConfig::load(name, &[]).expect("default vehicle loads");
        for m in [Maneuver::Turn, Maneuver::Zigzag, Maneuver::Surge] {
            g.bench_function(format!("{name}_{}", m.name()), |b| {
                b.iter(|| black_box(cfg.run(m).expect("runs")))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, model, maneuvers);
criterion_main!(benches);
