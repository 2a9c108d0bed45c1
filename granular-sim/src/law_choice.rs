//! Run-time choice of a contact law, mapped once at the edge onto compiled code: every
//! supported combination of normal x damping x tangential model is a monomorphised
//! [`ContactLaw`], built as a [`Law`] ([`LawSpec::law`], what a simulation is made of) or handed
//! to a [`LawVisitor`] (code that needs its type). No `dyn` on the per-pair path.

use crate::SimError;
use crate::simulation::Law;
use granular_core::{
    Attraction, ContactLaw, DampingModel, Frictionless, Hertz, HistoryFrame, HistorySpring, Hooke,
    LinearDashpot, Mindlin, NormalModel, RestitutionTarget, TangentialModel, Tsuji, Undamped,
    Viscoelastic,
};

/// Normal model names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum NormalChoice {
    /// Linear spring.
    Hooke,
    /// Hertz.
    Hertz,
}

/// Damping model names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum DampingChoice {
    /// LAMMPS `gran/*/history` (scaled by the contact radius with Hertz).
    Viscoelastic,
    /// Tsuji (constant e with Hertz).
    Tsuji,
    /// Linear dashpot.
    Linear,
    /// No damping.
    None,
}

/// Tangential model names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum TangentialChoice {
    /// Frictionless.
    None,
    /// LAMMPS classic history spring.
    History,
    /// Mindlin, rescaled as the contact radius changes.
    Mindlin,
}

/// Attraction policy names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum AttractionChoice {
    /// LAMMPS classic: the damped normal force may pull.
    Allow,
    /// LAMMPS `limit_damping`: `F_n >= 0`.
    Clamp,
}

/// History frame names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum FrameChoice {
    /// LAMMPS classic projection.
    Project,
    /// Projection keeping the length.
    Rotate,
}

crate::named!(NormalChoice, "normal model", Hooke => "hooke", Hertz => "hertz");
crate::named!(DampingChoice, "damping model", Viscoelastic => "viscoelastic", Tsuji => "tsuji",
    Linear => "linear", None => "none");
crate::named!(TangentialChoice, "tangential model", None => "none", History => "history",
    Mindlin => "mindlin");
crate::named!(AttractionChoice, "attraction policy", Allow => "allow", Clamp => "clamp");
crate::named!(FrameChoice, "history frame", Project => "project", Rotate => "rotate");

/// A law named at run time, with raw parameters in LAMMPS's conventions.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LawSpec {
    /// Normal model.
    pub normal: NormalChoice,
    /// Damping model.
    pub damping: DampingChoice,
    /// Tangential model.
    pub tangential: TangentialChoice,
    /// `Kn`.
    pub kn: f64,
    /// `Kt`.
    pub kt: f64,
    /// `gamma_n` (viscoelastic, linear) or `alpha` (Tsuji).
    pub damping_parameter: f64,
    /// `gamma_t`.
    pub gamma_t: f64,
    /// `mu_p`.
    pub friction: f64,
    /// Attraction policy.
    pub attraction: AttractionChoice,
    /// History frame.
    pub frame: FrameChoice,
    /// Calibrate the damping parameter to this restitution target instead.
    pub restitution: Option<RestitutionTarget>,
}

/// A normal model a run can be made of: the core's trait, comparable (a checkpoint is checked
/// against the scene's law) and saved whole in checkpoints.
pub trait Normal:
    NormalModel + PartialEq + serde::Serialize + serde::de::DeserializeOwned + 'static
{
}
impl<X: NormalModel + PartialEq + serde::Serialize + serde::de::DeserializeOwned + 'static> Normal
    for X
{
}

/// A damping model a run can be made of (as [`Normal`]).
pub trait Damping:
    DampingModel + PartialEq + serde::Serialize + serde::de::DeserializeOwned + 'static
{
}
impl<X: DampingModel + PartialEq + serde::Serialize + serde::de::DeserializeOwned + 'static> Damping
    for X
{
}

/// A tangential model a run can be made of (as [`Normal`], its contact histories saved too).
pub trait Tangential:
    TangentialModel<History: serde::Serialize + serde::de::DeserializeOwned>
    + PartialEq
    + serde::Serialize
    + serde::de::DeserializeOwned
    + 'static
{
}
impl<X> Tangential for X where
    X: TangentialModel<History: serde::Serialize + serde::de::DeserializeOwned>
        + PartialEq
        + serde::Serialize
        + serde::de::DeserializeOwned
        + 'static
{
}

/// The law built and type-erased, with its models' names ([`LawSpec::compiled`]).
struct Erased;

impl LawVisitor for Erased {
    type Output = (Box<dyn std::any::Any>, [&'static str; 3]);
    fn visit<N: Normal, D: Damping, T: Tangential>(
        self,
        law: ContactLaw<N, D, T>,
    ) -> Result<Self::Output, SimError> {
        Ok((Box::new(law), [N::NAME, D::NAME, T::NAME]))
    }
}

/// The law built and its type erased as a [`Law`] ([`LawSpec::law`]).
struct ToLaw;

impl LawVisitor for ToLaw {
    type Output = Law;
    fn visit<N: Normal, D: Damping, T: Tangential>(
        self,
        law: ContactLaw<N, D, T>,
    ) -> Result<Self::Output, SimError> {
        Ok(law.into())
    }
}

/// Something to do with a concrete law.
pub trait LawVisitor {
    /// What it gives back.
    type Output;
    /// Do it.
    fn visit<N: Normal, D: Damping, T: Tangential>(
        self,
        law: ContactLaw<N, D, T>,
    ) -> Result<Self::Output, SimError>;
}

impl LawSpec {
    /// The law compiled as `ContactLaw<N, D, T>`: an error where its models are others.
    pub fn compiled<N: Normal, D: Damping, T: Tangential>(
        &self,
    ) -> Result<ContactLaw<N, D, T>, SimError> {
        // One visitor for every target law (the law built once and erased, then downcast), not
        // one per target: a visitor per target would compile every law for each of them.
        let (law, names) = self.visit(Erased)?;
        law.downcast_ref::<ContactLaw<N, D, T>>()
            .copied()
            .ok_or_else(|| {
                SimError::Invalid(format!(
                    "the law {} + {} + {} is not the run's",
                    names[0], names[1], names[2]
                ))
            })
    }

    /// The law built, its type erased: what a [`crate::simulation::Simulation`] is made of.
    pub fn law(&self) -> Result<Law, SimError> {
        self.visit(ToLaw)
    }

    /// Build the law and hand it to `visitor`.
    pub fn visit<V: LawVisitor>(&self, visitor: V) -> Result<V::Output, SimError> {
        match self.normal {
            NormalChoice::Hooke => self.with_normal(Hooke::new(self.kn)?, visitor),
            NormalChoice::Hertz => self.with_normal(Hertz::new(self.kn)?, visitor),
        }
    }

    fn with_normal<N: Normal, V: LawVisitor>(
        &self,
        normal: N,
        visitor: V,
    ) -> Result<V::Output, SimError> {
        let p = self.damping_parameter;
        match self.damping {
            DampingChoice::Viscoelastic => {
                self.with_damping(normal, Viscoelastic::new(p)?, visitor)
            }
            DampingChoice::Tsuji => self.with_damping(normal, Tsuji::new(p)?, visitor),
            DampingChoice::Linear => self.with_damping(normal, LinearDashpot::new(p)?, visitor),
            DampingChoice::None => self.with_damping(normal, Undamped, visitor),
        }
    }

    fn with_damping<N: Normal, D: Damping, V: LawVisitor>(
        &self,
        normal: N,
        damping: D,
        visitor: V,
    ) -> Result<V::Output, SimError> {
        let frame = match self.frame {
            FrameChoice::Project => HistoryFrame::Project,
            FrameChoice::Rotate => HistoryFrame::Rotate,
        };
        match self.tangential {
            TangentialChoice::None => self.finish(normal, damping, Frictionless, visitor),
            TangentialChoice::History => self.finish(
                normal,
                damping,
                HistorySpring::new(self.kt, self.gamma_t, self.friction)?.with_frame(frame),
                visitor,
            ),
            TangentialChoice::Mindlin => self.finish(
                normal,
                damping,
                Mindlin::new(self.kt, self.gamma_t, self.friction)?.with_frame(frame),
                visitor,
            ),
        }
    }

    fn finish<N: Normal, D: Damping, T: Tangential, V: LawVisitor>(
        &self,
        normal: N,
        damping: D,
        tangential: T,
        visitor: V,
    ) -> Result<V::Output, SimError> {
        let attraction = match self.attraction {
            AttractionChoice::Allow => Attraction::Allow,
            AttractionChoice::Clamp => Attraction::Clamp,
        };
        let mut law = ContactLaw::new(normal, damping, tangential).with_attraction(attraction);
        if let Some(target) = self.restitution {
            if self.damping == DampingChoice::None {
                return Err(SimError::Invalid(
                    "--restitution needs a damping model (viscoelastic, tsuji or linear), not 'none'".into(),
                ));
            }
            law = law.with_restitution(target)?;
        }
        visitor.visit(law)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::Preset;

    /// A preset's law (Hertz + viscoelastic + history) compiles as its own type, equal to the
    /// law a visitor is handed, and not as another: the error names the spec's models.
    #[test]
    fn compiled_gives_the_law_of_its_own_type_only() {
        let spec = Preset::named("ds1").unwrap().law;
        struct Handed;
        impl LawVisitor for Handed {
            type Output = Option<ContactLaw<Hertz, Viscoelastic, HistorySpring>>;
            fn visit<N: Normal, D: Damping, T: Tangential>(
                self,
                law: ContactLaw<N, D, T>,
            ) -> Result<Self::Output, SimError> {
                Ok((&law as &dyn std::any::Any).downcast_ref().copied())
            }
        }
        let handed = spec
            .visit(Handed)
            .unwrap()
            .expect("the preset's law is Hertz + viscoelastic + history");
        let compiled = spec
            .compiled::<Hertz, Viscoelastic, HistorySpring>()
            .unwrap();
        assert_eq!(compiled, handed);
        let other = spec
            .compiled::<Hooke, Viscoelastic, HistorySpring>()
            .unwrap_err();
        assert_eq!(
            other.to_string(),
            format!(
                "the law {} + {} + {} is not the run's",
                Hertz::NAME,
                Viscoelastic::NAME,
                HistorySpring::NAME
            )
        );
    }
}
