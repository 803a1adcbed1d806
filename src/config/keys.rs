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
        let spec = self.with(design)?;
        Ok(super::leaves(spec.tree())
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
            .collect())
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
            matches!(&get("hull.mass_kg").stated, Stated::File { path, .. } if path.ends_with("robosalmon.toml"))
        );
        assert_eq!(get("tendon.offset_m").stated, Stated::Design);
        assert_eq!(get("tendon.offset_m").value, toml::Value::Float(0.03));
        assert!(keys.iter().any(|k| k.stated == Stated::Default));
        assert!(keys.iter().all(|k| k.key != "kind"));
    }
}
