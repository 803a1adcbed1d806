//! Catalogue variables: the catalogue file, the vehicle keys its columns set, the rows and
//! kinds chosen, and the levels they expand into (one a row, or one a row and gear ratio).

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::variables::{applies, Entry};
use crate::study::catalogue::Catalogue;
use crate::study::spec::{Member, SpecError, Variable, VariableSpec};

/// The levels of a catalogue variable, in catalogue order.
struct Levels {
    /// Each level's label: the row's name, with ` × ratio` when expanded over gear ratios.
    labels: Vec<String>,
    /// Each level's vehicle key values.
    sets: Vec<Vec<(String, f64)>>,
    /// Each level's numeric cells, by column.
    columns: Vec<BTreeMap<String, f64>>,
}

/// Whether `key` is a value (not a table) of some vehicle a variable of `scope` applies to.
fn has_value(members: &[Member], scope: Option<usize>, key: &str) -> bool {
    (0..members.len()).any(|k| {
        applies(scope, k)
            && members[k]
                .cfg
                .spec
                .value(key)
                .is_some_and(|x| !x.is_table())
    })
}

impl Entry<'_, '_> {
    /// A catalogue variable, and the catalogue file it reads: the file is found beside the
    /// study, else in the data folder; every key it sets is a value of a vehicle it applies
    /// to and every column it reads exists; the rows it names exist and some row matches.
    pub(super) fn catalogue(
        &self,
        v: &VariableSpec,
        scope: Option<usize>,
        members: &[Member],
    ) -> Result<(Variable, PathBuf), SpecError> {
        let Some(cat) = &v.catalogue else {
            return Err(self.err("type", "catalogue", "missing catalogue file".into()));
        };
        let cpath = crate::defaults::locate(Some(&self.cx.dir()), cat);
        let c = Catalogue::load(&cpath)?;
        if v.set.is_empty() {
            return Err(self.err(
                "type",
                "set",
                "map vehicle keys to catalogue columns in [variables.set]".into(),
            ));
        }
        for (vk, col) in &v.set {
            if !has_value(members, scope, vk) {
                return Err(self.err(
                    vk,
                    &format!("set.{vk}"),
                    format!("`{vk}` is not a value of the vehicle file"),
                ));
            }
            if !c.columns.contains(col) {
                return Err(self.err(
                    vk,
                    &format!("set.{vk}"),
                    format!("catalogue {} has no column `{col}`", cpath.display()),
                ));
            }
        }
        if let Some(g) = &v.gear_ratio_key {
            if !has_value(members, scope, g) {
                return Err(self.err(
                    "gear_ratio_key",
                    "gear_ratio_key",
                    format!("`{g}` is not a value of the vehicle file"),
                ));
            }
        }
        for r in &v.rows {
            if !c.rows.iter().any(|row| &row.name == r) {
                return Err(self.err(
                    "rows",
                    "rows",
                    format!("no row `{r}` in {}", cpath.display()),
                ));
            }
        }
        let levels = levels(&c, v)?;
        if levels.labels.is_empty() {
            return Err(self.err(
                "catalogue",
                "rows",
                "no catalogue row matches rows/kinds".into(),
            ));
        }
        let var = Variable::Catalogue {
            name: v.name.clone(),
            labels: levels.labels,
            sets: levels.sets,
            columns: levels.columns,
        };
        Ok((var, cpath))
    }
}

/// The levels of the rows of `c` that the entry chooses (by `rows` and `kinds`), each
/// expanded over its `gear_ratios` when the entry has a `gear_ratio_key`.
fn levels(c: &Catalogue, v: &VariableSpec) -> Result<Levels, SpecError> {
    let mut levels = Levels {
        labels: Vec::new(),
        sets: Vec::new(),
        columns: Vec::new(),
    };
    for row in &c.rows {
        if !v.rows.is_empty() && !v.rows.contains(&row.name) {
            continue;
        }
        if !v.kinds.is_empty()
            && !v
                .kinds
                .iter()
                .any(|k| c.cell(row, "kind").is_ok_and(|x| x == k))
        {
            continue;
        }
        let mut base = Vec::new();
        for (vk, col) in &v.set {
            base.push((vk.clone(), c.number(row, col)?));
        }
        let mut nums = BTreeMap::new();
        for col in &c.columns {
            if let Ok(x) = c.number(row, col) {
                nums.insert(col.clone(), x);
            }
        }
        match &v.gear_ratio_key {
            Some(g) => {
                for ratio in c.numbers(row, "gear_ratios")? {
                    let mut s = base.clone();
                    s.push((g.clone(), ratio));
                    levels.labels.push(format!("{} × {ratio}", row.name));
                    levels.sets.push(s);
                    levels.columns.push(nums.clone());
                }
            }
            None => {
                levels.labels.push(row.name.clone());
                levels.sets.push(base);
                levels.columns.push(nums);
            }
        }
    }
    Ok(levels)
}
