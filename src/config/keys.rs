//! Every key of a vehicle with its value, unit, provenance and stated range: what `robosalmon
//! keys` lists, so that a user can see what a `--set`, a study variable or a fit may name.

use std::path::PathBuf;

use super::{Assignment, Model, VehicleKind, VehicleSpec};
use crate::provenance::Tag;

/// Where the value of a key comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stated {
    /// Written in this file (the vehicle file, or the hull file for `hull.*`), at this line.
    File {
        /// The file that writes it.
        path: PathBuf,
        /// Its 1-based line.
        line: usize,
    },
    /// Set by the design (a `--set`), over what the file says.
    Design,
    /// Not written: the program's default for it.
    Default,
    /// Not a key of the file: computed when the vehicle is built from the keys named here.
    Derived {
        /// The keys it is computed from.
        from: &'static [&'static str],
    },
}

/// A value computed when a vehicle is built, never stated beside what it derives from.
#[derive(Debug, Clone, Copy)]
pub struct DerivedValue {
    /// Its key path.
    pub key: &'static str,
    /// The kinds of vehicle that derive it.
    pub kinds: &'static [VehicleKind],
    /// The keys it is computed from.
    pub from: &'static [&'static str],
    /// How, with its source (what `keys` shows).
    pub how: &'static str,
    /// The formula, short (what a refusal shows), and what else may stand in for it.
    pub formula: &'static str,
    /// Whether a file may state a measured value in its place (a weighed mass): the
    /// measurement then replaces the derivation. Otherwise stating it is refused.
    pub measured: bool,
    /// Its value on the built model (`None`: the model does not derive it, e.g. a hull given
    /// by its coefficients).
    pub value: fn(&Model) -> Option<f64>,
}

const ALL: &[VehicleKind] = &[
    VehicleKind::Tendon,
    VehicleKind::Propeller,
    VehicleKind::Auv,
];
const TENDON: &[VehicleKind] = &[VehicleKind::Tendon];
const HULL_INPUTS: &[&str] = &[
    "hull.semi_major_m",
    "hull.semi_minor_m",
    "hull.ballast_kg",
    "environment.water_density_kg_m3",
];
const FIN_PLANFORM: &[&str] = &[
    "tail.peduncle_depth_m",
    "tail.fin_span_m",
    "tail.fin_chord_m",
];
/// The inputs of the tail's mass distribution (`model/tail_mass.rs`), with any further ones.
macro_rules! tail_mass_inputs {
    ($($extra:literal),*) => {
        &[
            "tail.mass_kg",
            "tail.joints",
            "tail.link_length_m",
            "tail.peduncle_depth_m",
            "tail.fin_span_m",
            "tail.fin_chord_m",
            "tail.fin_thickness_m",
            "tail.fin_density_kg_m3",
            $($extra),*
        ]
    };
}
const TAIL_MASS: &[&str] = tail_mass_inputs!();

/// The tail's mass of a tendon vehicle.
fn tail_of(m: &Model) -> Option<&crate::model::tail_mass::TailMass> {
    match m {
        Model::Tendon(v) => Some(&v.tail_mass),
        _ => None,
    }
}

/// The derived values (docs/model.md §2.3a, §3.1).
pub const DERIVED: &[DerivedValue] = &[
    DerivedValue {
        key: "hull.mass_kg",
        kinds: ALL,
        from: HULL_INPUTS,
        how: "ρ·(4/3)πab² + ballast: the displaced water plus the ballast (Archimedes); a weighed `mass_kg` in the hull file replaces it",
        formula: "ρ·(4/3)πab² + ballast: set one of those, or write a weighed `mass_kg` in the hull file",
        measured: true,
        value: |m| Some(m.hull().mass_kg),
    },
    DerivedValue {
        key: "hull.net_buoyancy_n",
        kinds: ALL,
        from: HULL_INPUTS,
        how: "B − W = (ρ·(4/3)πab² − m)·g, the mass derived or weighed: 0 when neutrally buoyant, > 0 when the vehicle rises",
        formula: "(ρ·(4/3)πab² − m)·g, −g·ballast without a weighed mass: set one of those",
        measured: false,
        value: |m| Some(m.hull().net_buoyancy_n()),
    },
    DerivedValue {
        key: "tail.fin_area_m2",
        kinds: TENDON,
        from: FIN_PLANFORM,
        how: "(h_p + s)/2 · c: the trapezoid from the peduncle's depth to the trailing-edge span over the chord, the planform the fin's added-mass strips integrate; the fin's drag and mass use it",
        formula: "(h_p + s)/2 · c: set one of those",
        measured: false,
        value: |m| match m {
            Model::Tendon(v) => Some(v.p.tail.fin_area_m2()),
            _ => None,
        },
    },
    DerivedValue {
        key: "tail.fin_mass_kg",
        kinds: TENDON,
        from: &[
            "tail.peduncle_depth_m",
            "tail.fin_span_m",
            "tail.fin_chord_m",
            "tail.fin_thickness_m",
            "tail.fin_density_kg_m3",
        ],
        how: "ρ_f · A_fin · t_f: a plate of the fin's planform; part of tail.mass_kg",
        formula: "ρ_f · A_fin · t_f: set one of those",
        measured: false,
        value: |m| tail_of(m).map(|t| t.fin_kg),
    },
    DerivedValue {
        key: "tail.length_m",
        kinds: TENDON,
        from: &["tail.joints", "tail.link_length_m", "tail.fin_chord_m"],
        how: "n·l + c_f: the jointed tail and the fin behind the stern",
        formula: "n·l + c_f: set one of those",
        measured: false,
        value: |m| tail_of(m).map(|t| t.length_m),
    },
    DerivedValue {
        key: "tail.centroid_x_m",
        kinds: TENDON,
        // Body x: measured from the stern, at −a.
        from: tail_mass_inputs!("hull.semi_major_m"),
        how: "body x of the tail's centre of mass: the links' mass (m_t − m_f) spread along n·l behind the stern, the fin's at its planform's centroid",
        formula: "the links' and the fin's centroids weighted by their masses: set one of those",
        measured: false,
        value: |m| tail_of(m).map(|t| t.centroid_x_m),
    },
    DerivedValue {
        key: "tail.bend_inertia_kg_m2",
        kinds: TENDON,
        from: TAIL_MASS,
        how: "J_Θ: the bending tail's kinetic energy per ½Θ̇² at the straight tail, links turning at kΘ̇/n, the fin at Θ̇",
        formula: "Σ m_k |∂p_k/∂Θ|² + own rotation: set one of those",
        measured: false,
        value: |m| tail_of(m).map(|t| t.bend_inertia_kg_m2),
    },
    DerivedValue {
        key: "servo.load_inertia_kg_m2",
        kinds: TENDON,
        from: tail_mass_inputs!("tendon.arm_radius_m", "tendon.offset_m"),
        how: "(r/b_t)² J_Θ: the bending tail reflected through the tendons to the servo's output shaft at the straight tail (horn ≈ 1e-6 kg·m² left out)",
        formula: "(r/b_t)² J_Θ of the tail: set one of those",
        measured: false,
        value: |m| match m {
            Model::Tendon(v) => v.servo.p.load_inertia_kg_m2,
            _ => None,
        },
    },
];

/// The derived value a key names for a vehicle of `kind`, if it is one.
#[must_use]
pub fn derived(key: &str, kind: VehicleKind) -> Option<&'static DerivedValue> {
    DERIVED
        .iter()
        .find(|d| d.key == key && d.kinds.contains(&kind))
}

/// Why a derived value cannot be set, in one line naming what it derives from.
#[must_use]
pub fn derived_refusal(d: &DerivedValue) -> String {
    let from: Vec<String> = d.from.iter().map(|k| format!("`{k}`")).collect();
    format!(
        "`{}` is derived from {} as {}",
        d.key,
        from.join(", "),
        d.formula
    )
}

/// One key of a vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    /// The dotted key path (`tendon.arm_radius_m`, `hull.mass_kg`).
    pub key: String,
    /// Its value, the design applied.
    pub value: toml::Value,
    /// The unit its name states ([`crate::names::unit`]); `None` when the name states none.
    pub unit: Option<&'static str>,
    /// How the value came about, if the file says.
    pub tag: Option<Tag>,
    /// The physical range the file states for it.
    pub range: Option<(f64, f64)>,
    /// The source or justification the file gives (empty: none).
    pub source: String,
    /// Where the value comes from.
    pub stated: Stated,
}

impl VehicleSpec {
    /// Every key of the vehicle that a design may set (all but `kind`), in key order, with
    /// `design` applied (the keys it sets are marked [`Stated::Design`]).
    ///
    /// # Errors
    /// As [`VehicleSpec::with`], for a design the vehicle refuses.
    pub fn keys(&self, design: &[Assignment]) -> Result<Vec<Key>, crate::error::LoadError> {
        let built = self.build(design)?;
        let spec = &built.spec;
        let mut keys: Vec<Key> = super::leaves(spec.tree())
            .into_iter()
            .filter(|(key, _)| key != "kind")
            .map(|(key, value)| {
                let a = self.annotations().iter().find(|a| a.key == key);
                let stated = if design.iter().any(|d| d.key.as_str() == key) {
                    Stated::Design
                } else {
                    match (a, self.sources().stated(&key)) {
                        (Some(a), _) if a.line > 0 => Stated::File {
                            path: a.file.clone(),
                            line: a.line,
                        },
                        (_, Some((path, line))) => Stated::File {
                            path: path.to_path_buf(),
                            line,
                        },
                        _ => Stated::Default,
                    }
                };
                Key {
                    unit: crate::names::unit(&key),
                    tag: a.and_then(|a| a.tag),
                    range: a.and_then(|a| a.range),
                    source: a.map(|a| a.source.clone()).unwrap_or_default(),
                    value: value.clone(),
                    key,
                    stated,
                }
            })
            .collect();
        // The derived values: a spheroid hull's (a coefficient hull states its mass and
        // buoyancy) unless the file states a weighed mass, and the tail's.
        let spheroid = spec.value("hull.semi_major_m").is_some();
        for d in DERIVED {
            if spec.value(d.key).is_some()
                || !d.kinds.contains(&spec.kind())
                || (d.key.starts_with("hull.") && !spheroid)
            {
                continue;
            }
            if let Some(value) = (d.value)(&built.model) {
                keys.push(Key {
                    key: d.key.to_string(),
                    value: toml::Value::Float(value),
                    unit: crate::names::unit(d.key),
                    tag: Some(Tag::Derived),
                    range: None,
                    source: d.how.to_string(),
                    stated: Stated::Derived { from: d.from },
                });
            }
        }
        keys.sort_by(|a, b| a.key.cmp(&b.key));
        Ok(keys)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_is_listed_with_its_unit_range_and_where_it_is_written() {
        let spec = VehicleSpec::load("tendon").unwrap();
        let design = spec.parse_sets(&["tendon.offset_m=0.03".into()]).unwrap();
        let keys = spec.keys(&design).unwrap();
        let get = |k: &str| keys.iter().find(|x| x.key == k).unwrap();
        let arm = get("tendon.arm_radius_m");
        assert_eq!(arm.unit, Some("m"));
        assert_eq!(arm.tag, Some(Tag::Estimate));
        assert_eq!(arm.range, Some((0.010, 0.025)));
        assert!(matches!(&arm.stated, Stated::File { path, .. } if path.ends_with("tendon.toml")));
        assert!(
            matches!(&get("hull.ballast_kg").stated, Stated::File { path, .. } if path.ends_with("robosalmon.toml"))
        );
        // The mass is derived, from the semi-axes, the ballast and the water.
        let mass = get("hull.mass_kg");
        assert_eq!(mass.tag, Some(Tag::Derived));
        assert!(
            matches!(mass.stated, Stated::Derived { from } if from.contains(&"hull.semi_minor_m"))
        );
        let want = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.30 * 0.075 * 0.075;
        assert!(
            (mass.value.as_float().unwrap() - want).abs() < 1e-12,
            "{mass:?}"
        );
        assert_eq!(get("hull.net_buoyancy_n").value.as_float(), Some(0.0));
        assert_eq!(get("tendon.offset_m").stated, Stated::Design);
        assert_eq!(get("tendon.offset_m").value, toml::Value::Float(0.03));
        assert!(keys.iter().any(|k| k.stated == Stated::Default));
        assert!(keys.iter().all(|k| k.key != "kind"));
    }
}
