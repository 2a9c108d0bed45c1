//! The contact law erased at the pair loop's boundary: [`Simulation`] is not generic. It holds
//! one [`Kernel`], the law `ContactLaw<N, D, T>` with its material table and its typed
//! histories behind one trait object, so that only the pair loop and the histories'
//! bookkeeping (carried over a rebuild, renumbered by a sort) are compiled for each of the
//! law's combinations; the protocols, the runner, checkpoints and the command line once.
//!
//! A checkpoint stores the law's model names beside the law (`law.models`) and rebuilds the
//! typed kernel from them. One written before they were stored (checkpoint formats 1 and 2)
//! is read as the models of the law its reader expects ([`Law::upgrade_saved`]: what those
//! versions did, which read a checkpoint as the run's law's type), and refused, naming its
//! format, where no law is expected ([`super::Simulation::load`]).

use super::pair_loop::{PairForce, PairPass, SCATTER_PARTS, ScatterPart, engaged, evaluate_typed};
use crate::SimError;
use crate::law_choice::{Damping, Normal, Tangential};
use granular_core::{
    ContactLaw, DampingModel, Frictionless, Hertz, HistorySpring, Hooke, LinearDashpot, Mindlin,
    NormalModel, TangentialModel, Tsuji, Undamped, Viscoelastic,
};
use std::any::Any;

/// What the engine asks of its contact law, its material table and its histories, whatever
/// their types: one dynamic call per force evaluation, rebuild or sort, none per pair.
pub(super) trait PairKernel: std::fmt::Debug + Send + Sync + Any {
    /// The models' names (normal, damping, tangential), as [`NormalModel::NAME`] gives them.
    fn names(&self) -> [&'static str; 3];
    fn as_any(&self) -> &dyn Any;
    fn boxed(&self) -> Box<dyn PairKernel>;
    /// The law alone: no material table, no histories.
    fn law_only(&self) -> Box<dyn PairKernel>;
    /// Whether `other` holds the same law (its table and histories aside).
    fn same_law(&self, other: &dyn PairKernel) -> bool;
    /// The law, its table and its histories as JSON (without the names).
    fn to_value(&self) -> serde_json::Result<serde_json::Value>;
    /// Whether the tangential model exerts torques (spins are integrated only then).
    fn exerts_torque(&self) -> bool;
    /// The damping parameter of the (first) law (`gamma_n`, or Tsuji's `alpha`; 0 undamped).
    fn damping_parameter(&self) -> f64;
    /// The pair loop over `pass.pairs` (see [`super::Simulation::evaluate_pairs`]).
    fn evaluate(
        &mut self,
        pass: &PairPass<'_>,
        codes: &mut [u8],
        parts: &mut [ScatterPart; SCATTER_PARTS],
        records: Option<&mut [PairForce]>,
    );
    /// Carry the histories from the pairs `old` (their order) to the pairs `new` (increasing).
    fn carry_over(&mut self, old: &[(u32, u32)], new: &[(u32, u32)]);
    /// Renumber the pairs by `renumbered[old index]`, each history seen from the pair's new
    /// first grain (reversed where the order swaps).
    fn renumber(&mut self, pairs: &mut [(u32, u32)], renumbered: &[u32]);
    /// Set each pair's [`crate::neighbors::ENGAGED`] bit in `codes` (pair order) where its
    /// history is not at rest, and clear it where it is.
    fn mark_engaged(&self, codes: &mut [u8]);
    /// Every history back to rest.
    fn clear_histories(&mut self);
    /// No pairs, no histories.
    fn drop_histories(&mut self);
    fn history_count(&self) -> usize;
    /// The history of pair `k`, boxed for a typed read.
    fn history(&self, k: usize) -> Option<Box<dyn Any>>;
    /// Laws in the material table (0 with one material).
    fn table_len(&self) -> usize;
    /// Set the material table from laws of this kernel's type.
    fn set_table(&mut self, laws: &[Law]) -> Result<(), SimError>;
    /// The law's parameters within their limits.
    fn validate_law(&self) -> Result<(), SimError>;
}

/// One law's kernel: the law, its material table and its histories in the neighbour list's
/// pair order.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(bound(serialize = "", deserialize = ""))]
pub(super) struct Typed<N: Normal, D: Damping, T: Tangential> {
    pub(super) law: ContactLaw<N, D, T>,
    /// The law of each pair of materials, `m_i * materials + m_j` (symmetric), where the grains
    /// are of several materials; empty for one (`law`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) material_laws: Vec<ContactLaw<N, D, T>>,
    #[serde(default)]
    pub(super) histories: Vec<T::History>,
}

impl<N: Normal, D: Damping, T: Tangential> PairKernel for Typed<N, D, T> {
    fn names(&self) -> [&'static str; 3] {
        [N::NAME, D::NAME, T::NAME]
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn boxed(&self) -> Box<dyn PairKernel> {
        Box::new(self.clone())
    }

    fn law_only(&self) -> Box<dyn PairKernel> {
        Box::new(Self::of(self.law))
    }

    fn same_law(&self, other: &dyn PairKernel) -> bool {
        other
            .as_any()
            .downcast_ref::<Self>()
            .is_some_and(|o| o.law == self.law)
    }

    fn to_value(&self) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(self)
    }

    fn exerts_torque(&self) -> bool {
        T::EXERTS_TORQUE
    }

    fn damping_parameter(&self) -> f64 {
        self.law.damping.parameter()
    }

    fn evaluate(
        &mut self,
        pass: &PairPass<'_>,
        codes: &mut [u8],
        parts: &mut [ScatterPart; SCATTER_PARTS],
        records: Option<&mut [PairForce]>,
    ) {
        evaluate_typed(self, pass, codes, parts, records);
    }

    fn mark_engaged(&self, codes: &mut [u8]) {
        for (code, history) in codes.iter_mut().zip(&self.histories) {
            *code = engaged::<T>(*code, history);
        }
    }

    fn carry_over(&mut self, old: &[(u32, u32)], new: &[(u32, u32)]) {
        let mut kept: Vec<((u32, u32), T::History)> = old
            .iter()
            .copied()
            .zip(std::mem::take(&mut self.histories))
            .filter(|(_, h)| !T::at_rest(h))
            .collect();
        if !kept.is_sorted_by_key(|(p, _)| *p) {
            kept.sort_unstable_by_key(|(p, _)| *p);
        }
        // Both lists are in increasing pair order: carry the histories over by a merge.
        let mut k = 0;
        self.histories = new
            .iter()
            .map(|pair| {
                while k < kept.len() && kept[k].0 < *pair {
                    k += 1;
                }
                match kept.get(k) {
                    Some((p, h)) if p == pair => *h,
                    _ => T::History::default(),
                }
            })
            .collect();
    }

    fn renumber(&mut self, pairs: &mut [(u32, u32)], renumbered: &[u32]) {
        for (pair, history) in pairs.iter_mut().zip(&mut self.histories) {
            let (i, j) = (renumbered[pair.0 as usize], renumbered[pair.1 as usize]);
            *pair = if i < j {
                (i, j)
            } else {
                *history = T::reversed(history);
                (j, i)
            };
        }
    }

    fn clear_histories(&mut self) {
        self.histories
            .iter_mut()
            .for_each(|h| *h = T::History::default());
    }

    fn drop_histories(&mut self) {
        self.histories.clear();
    }

    fn history_count(&self) -> usize {
        self.histories.len()
    }

    fn history(&self, k: usize) -> Option<Box<dyn Any>> {
        self.histories.get(k).map(|h| Box::new(*h) as Box<dyn Any>)
    }

    fn table_len(&self) -> usize {
        self.material_laws.len()
    }

    fn set_table(&mut self, laws: &[Law]) -> Result<(), SimError> {
        let mut table = Vec::with_capacity(laws.len());
        for (k, law) in laws.iter().enumerate() {
            let typed = law.typed::<N, D, T>().ok_or_else(|| {
                let [n, d, t] = law.names();
                SimError::Invalid(format!(
                    "material laws[{k}]: {n} + {d} + {t} is not the simulation's law ({} + {} + \
                     {})",
                    N::NAME,
                    D::NAME,
                    T::NAME
                ))
            })?;
            table.push(typed);
        }
        self.material_laws = table;
        Ok(())
    }

    fn validate_law(&self) -> Result<(), SimError> {
        let law = &self.law;
        granular_core::positive("law.normal.stiffness", law.normal.stiffness())?;
        law.damping.with_parameter(law.damping.parameter())?;
        granular_core::non_negative("law.tangential.friction", law.tangential.friction())?;
        let stiffness = law.tangential.tangent_stiffness(1.0, 1e-3, 1.0);
        granular_core::non_negative("law.tangential.stiffness", stiffness)?;
        Ok(())
    }
}

impl<N: Normal, D: Damping, T: Tangential> Typed<N, D, T> {
    fn of(law: ContactLaw<N, D, T>) -> Self {
        Self {
            law,
            material_laws: Vec::new(),
            histories: Vec::new(),
        }
    }
}

/// A contact law of any of the supported combinations, its type erased: what a
/// [`Simulation`](super::Simulation) is made of. From any `ContactLaw<N, D, T>` with `.into()`;
/// compared with one by `==`; read back as its type with [`Law::typed`].
pub struct Law(pub(super) Box<dyn PairKernel>);

impl Law {
    /// The models' names: normal, damping, tangential.
    pub fn names(&self) -> [&'static str; 3] {
        self.0.names()
    }

    /// The law as `ContactLaw<N, D, T>`, or `None` where its models are others.
    pub fn typed<N: Normal, D: Damping, T: Tangential>(&self) -> Option<ContactLaw<N, D, T>> {
        self.0
            .as_any()
            .downcast_ref::<Typed<N, D, T>>()
            .map(|k| k.law)
    }

    /// The damping parameter: `gamma_n` (viscoelastic, linear), Tsuji's `alpha`, 0 undamped; a
    /// law built with a restitution target holds the one calibrated to it.
    pub fn damping_parameter(&self) -> f64 {
        self.0.damping_parameter()
    }

    /// Bring a simulation saved before the law's models were (checkpoint formats 1 and 2: its
    /// law without `models`, its `histories` and `material_laws` beside the other fields) to
    /// format 3 as a simulation of this law's models, as those versions read it (as the run's
    /// law's type); the caller then compares the law read with its own. A simulation of format
    /// 3 (or anything else) is left as it is.
    pub(crate) fn upgrade_saved(&self, sim: &mut serde_json::Value) {
        let Some(fields) = sim.as_object_mut() else {
            return;
        };
        let old = match fields.get("law") {
            Some(serde_json::Value::Object(law)) if !law.contains_key("models") => {
                fields.remove("law")
            }
            _ => return,
        };
        let mut kernel = serde_json::Map::new();
        kernel.insert("law".into(), old.unwrap_or_default());
        for key in ["material_laws", "histories"] {
            if let Some(value) = fields.remove(key) {
                kernel.insert(key.into(), value);
            }
        }
        let names = self.names().map(serde_json::Value::from);
        kernel.insert("models".into(), serde_json::Value::from(names.to_vec()));
        fields.insert("law".into(), serde_json::Value::Object(kernel));
    }

    /// The kernel of a simulation made of this law: no table, no histories.
    pub(super) fn kernel(&self) -> Kernel {
        Kernel(self.0.law_only())
    }
}

impl<N: Normal, D: Damping, T: Tangential> From<ContactLaw<N, D, T>> for Law {
    fn from(law: ContactLaw<N, D, T>) -> Self {
        Self(Box::new(Typed::of(law)))
    }
}

impl Clone for Law {
    fn clone(&self) -> Self {
        Self(self.0.law_only())
    }
}

impl std::fmt::Debug for Law {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl PartialEq for Law {
    fn eq(&self, other: &Self) -> bool {
        self.0.same_law(other.0.as_ref())
    }
}

impl<N: Normal, D: Damping, T: Tangential> PartialEq<ContactLaw<N, D, T>> for Law {
    fn eq(&self, other: &ContactLaw<N, D, T>) -> bool {
        self.typed::<N, D, T>().is_some_and(|law| law == *other)
    }
}

impl serde::Serialize for Law {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        Kernel(self.0.law_only()).serialize(serializer)
    }
}

impl<'de> serde::Deserialize<'de> for Law {
    fn deserialize<De: serde::Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
        let kernel = Kernel::deserialize(deserializer)?;
        Ok(Self(kernel.0.law_only()))
    }
}

/// The simulation's law, material table and histories (one trait object). Saved as
/// `{"models": [normal, damping, tangential], "law": ..., "material_laws": ..., "histories": ...}`.
#[derive(Debug)]
pub(super) struct Kernel(pub(super) Box<dyn PairKernel>);

impl Clone for Kernel {
    fn clone(&self) -> Self {
        Self(self.0.boxed())
    }
}

impl std::ops::Deref for Kernel {
    type Target = dyn PairKernel;
    fn deref(&self) -> &Self::Target {
        self.0.as_ref()
    }
}

impl std::ops::DerefMut for Kernel {
    fn deref_mut(&mut self) -> &mut Self::Target {
        self.0.as_mut()
    }
}

impl serde::Serialize for Kernel {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error;
        let mut value = self.0.to_value().map_err(S::Error::custom)?;
        let names = self.0.names().map(serde_json::Value::from);
        if let Some(map) = value.as_object_mut() {
            map.insert("models".into(), serde_json::Value::from(names.to_vec()));
        }
        value.serialize(serializer)
    }
}

impl<'de> serde::Deserialize<'de> for Kernel {
    fn deserialize<De: serde::Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
        use serde::de::Error;
        let mut value = serde_json::Value::deserialize(deserializer)?;
        let models = value
            .as_object_mut()
            .and_then(|map| map.remove("models"))
            .ok_or_else(|| {
                De::Error::custom(
                    "law.models is missing: a checkpoint of format 1 or 2, written before the \
                     law's models were saved with it, read where no law is expected (a run's \
                     checkpoint is read as its run's law)",
                )
            })?;
        let names: [String; 3] = serde_json::from_value(models).map_err(|e| {
            De::Error::custom(format!(
                "law.models: {e} (three names: normal, damping, tangential)"
            ))
        })?;
        from_names(&names, value)
            .map(Kernel)
            .map_err(De::Error::custom)
    }
}

/// The typed kernel of the models `names` read from `value`.
fn from_names(
    names: &[String; 3],
    value: serde_json::Value,
) -> Result<Box<dyn PairKernel>, String> {
    match names[0].as_str() {
        Hooke::NAME => with_normal::<Hooke>(names, value),
        Hertz::NAME => with_normal::<Hertz>(names, value),
        other => Err(unknown("normal", other, &[Hooke::NAME, Hertz::NAME])),
    }
}

fn with_normal<N: Normal>(
    names: &[String; 3],
    value: serde_json::Value,
) -> Result<Box<dyn PairKernel>, String> {
    match names[1].as_str() {
        Viscoelastic::NAME => with_damping::<N, Viscoelastic>(names, value),
        Tsuji::NAME => with_damping::<N, Tsuji>(names, value),
        LinearDashpot::NAME => with_damping::<N, LinearDashpot>(names, value),
        Undamped::NAME => with_damping::<N, Undamped>(names, value),
        other => Err(unknown(
            "damping",
            other,
            &[
                Viscoelastic::NAME,
                Tsuji::NAME,
                LinearDashpot::NAME,
                Undamped::NAME,
            ],
        )),
    }
}

fn with_damping<N: Normal, D: Damping>(
    names: &[String; 3],
    value: serde_json::Value,
) -> Result<Box<dyn PairKernel>, String> {
    match names[2].as_str() {
        Frictionless::NAME => typed::<N, D, Frictionless>(value),
        HistorySpring::NAME => typed::<N, D, HistorySpring>(value),
        Mindlin::NAME => typed::<N, D, Mindlin>(value),
        other => Err(unknown(
            "tangential",
            other,
            &[Frictionless::NAME, HistorySpring::NAME, Mindlin::NAME],
        )),
    }
}

fn typed<N: Normal, D: Damping, T: Tangential>(
    value: serde_json::Value,
) -> Result<Box<dyn PairKernel>, String> {
    let kernel: Typed<N, D, T> = serde_json::from_value(value).map_err(|e| format!("law: {e}"))?;
    Ok(Box::new(kernel))
}

fn unknown(which: &str, name: &str, known: &[&str]) -> String {
    format!(
        "law.models: the {which} model '{name}' is not one of {}",
        known.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::Preset;

    /// A law saved and read back is the same law, of the same type; one without its models
    /// (an older checkpoint's) is refused naming its format, an unknown model naming the
    /// models known.
    #[test]
    fn a_law_round_trips_and_old_or_unknown_ones_are_refused() {
        let typed = Preset::named("ds1").unwrap().law().unwrap();
        let law = Law::from(typed);
        let text = serde_json::to_string(&law).unwrap();
        let back: Law = serde_json::from_str(&text).unwrap();
        assert_eq!(back, law);
        assert!(back == typed);
        assert_eq!(
            back.typed::<Hertz, Viscoelastic, HistorySpring>(),
            Some(typed)
        );
        assert_eq!(back.typed::<Hooke, Viscoelastic, HistorySpring>(), None);
        let old = serde_json::to_string(&serde_json::json!({ "law": typed })).unwrap();
        let refused = serde_json::from_str::<Law>(&old).unwrap_err().to_string();
        assert!(refused.contains("format 1 or 2"), "{refused}");
        let unknown = text.replace("\"hertz\"", "\"jkr\"");
        let refused = serde_json::from_str::<Law>(&unknown)
            .unwrap_err()
            .to_string();
        assert!(
            refused.contains("'jkr' is not one of hooke, hertz"),
            "{refused}"
        );
    }

    /// Every one of the 24 combinations a scene can name is saved with its models and reads
    /// back as the same law of its own type.
    #[test]
    fn every_combination_reads_back_as_its_type() {
        use crate::law_choice::{DampingChoice, NormalChoice, TangentialChoice};
        use crate::names::Named;
        let ds1 = Preset::named("ds1").unwrap().law;
        let mut seen = std::collections::BTreeSet::new();
        for &normal in NormalChoice::ALL {
            for &damping in DampingChoice::ALL {
                for &tangential in TangentialChoice::ALL {
                    let spec = crate::law_choice::LawSpec {
                        normal,
                        damping,
                        tangential,
                        // Tsuji's alpha is of order one; the dashpots' gamma_n DS1's.
                        damping_parameter: match damping {
                            DampingChoice::Tsuji => 0.5,
                            _ => ds1.damping_parameter,
                        },
                        restitution: None,
                        ..ds1
                    };
                    let law = spec.law().unwrap();
                    let text = serde_json::to_string(&law).unwrap();
                    let back: Law = serde_json::from_str(&text).unwrap();
                    assert_eq!(back, law, "{text}");
                    assert_eq!(back.names(), law.names());
                    seen.insert(law.names());
                }
            }
        }
        assert_eq!(seen.len(), 24);
    }
}
