//! Choices a user names in text (flags, scene files): enums that read from and print as their
//! lower-case names, with the list of names for help texts and error messages.

/// An enum named by lower-case words.
pub trait Named: Sized + Copy + 'static {
    /// What the choice is of, for error messages ("damping model").
    const WHAT: &'static str;
    /// Every variant, in declaration order.
    const ALL: &'static [Self];
    /// The names, in the order of [`Named::ALL`].
    const NAMES: &'static [&'static str];

    /// This variant's name.
    fn name(self) -> &'static str;

    /// The variant named `text`, or an error naming the text and the choices.
    fn parse(text: &str) -> Result<Self, String> {
        Self::ALL
            .iter()
            .zip(Self::NAMES)
            .find(|(_, name)| **name == text)
            .map(|(v, _)| *v)
            .ok_or_else(|| {
                format!(
                    "unknown {} '{text}' (known: {})",
                    Self::WHAT,
                    Self::NAMES.join(", ")
                )
            })
    }
}

/// Implement [`Named`], `FromStr`, `Display` and the conversions from `String` and to
/// `&'static str` (for `#[serde(try_from = "String", into = "&'static str")]`, whose errors
/// then list the names) for an enum: `named!(Type, "what", Variant => "name", ...)`.
#[macro_export]
macro_rules! named {
    ($ty:ty, $what:literal, $($variant:ident => $name:literal),+ $(,)?) => {
        impl $crate::names::Named for $ty {
            const WHAT: &'static str = $what;
            const ALL: &'static [Self] = &[$(<$ty>::$variant),+];
            const NAMES: &'static [&'static str] = &[$($name),+];
            fn name(self) -> &'static str {
                match self {
                    $(<$ty>::$variant => $name),+
                }
            }
        }
        impl core::str::FromStr for $ty {
            type Err = String;
            fn from_str(text: &str) -> Result<Self, String> {
                <$ty as $crate::names::Named>::parse(text)
            }
        }
        impl TryFrom<String> for $ty {
            type Error = String;
            fn try_from(text: String) -> Result<Self, String> {
                <$ty as $crate::names::Named>::parse(&text)
            }
        }
        impl From<$ty> for &'static str {
            fn from(value: $ty) -> Self {
                $crate::names::Named::name(value)
            }
        }
        impl core::fmt::Display for $ty {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str($crate::names::Named::name(*self))
            }
        }
    };
}
