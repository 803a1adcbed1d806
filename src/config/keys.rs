//! Every key of a vehicle with its value, unit, provenance and stated range: what `robosalmon
//! keys` lists, so that a user can see what a `--set`, a study variable or a fit may name.

use std::path::PathBuf;

use super::{Assignment, VehicleSpec};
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
    /// The keys it is computed from.
    pub from: &'static [&'static str],
    /// How, with its source (what `keys` shows).
    pub how: &'static str,
    /// The formula, short (what a refusal shows), and what else may stand in for it.
    pub formula: &'static str,
    /// Its value on the built hull.
    pub value: fn(&crate::model::hull::Hull) -> f64,
}

/// The derived values of a spheroid hull (docs/model.md §3.1).
pub const DERIVED: &[DerivedValue] = &[
    DerivedValue {
        key: "hull.mass_kg",
        from: &[
            "hull.semi_major_m",
            "hull.semi_minor_m",
            "hull.ballast_kg",
            "environment.water_density_kg_m3",
        ],
        how: "ρ·(4/3)πab² + ballast: the displaced water plus the ballast (Archimedes); a weighed `mass_kg` in the hull file replaces it",
        formula: "ρ·(4/3)πab² + ballast: set one of those, or write a weighed `mass_kg` in the hull file",
        value: |h| h.mass_kg,
    },
    DerivedValue {
        key: "hull.net_buoyancy_n",
        from: &[
            "hull.semi_major_m",
            "hull.semi_minor_m",
            "hull.ballast_kg",
            "environment.water_density_kg_m3",
        ],
        how: "B − W = (ρ·(4/3)πab² − m)·g, the mass derived or weighed: 0 when neutrally buoyant, > 0 when the vehicle rises",
        formula: "(ρ·(4/3)πab² − m)·g, −g·ballast without a weighed mass: set one of those",
        value: crate::model::hull::Hull::net_buoyancy_n,
    },
];

/// The derived value a key names, if it is one.
#[must_use]
pub fn derived(key: &str) -> Option<&'static DerivedValue> {
    DERIVED.iter().find(|d| d.key == key)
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
        // The derived values of a spheroid hull (a coefficient hull states its mass and
        // buoyancy), unless the file states a weighed mass.
        if spec.value("hull.semi_major_m").is_some() {
            let hull = built.model.hull();
            for d in DERIVED {
                if spec.value(d.key).is_some() {
                    continue;
                }
                let value = (d.value)(hull);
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
            keys.sort_by(|a, b| a.key.cmp(&b.key));
        }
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
