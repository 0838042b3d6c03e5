//! How a tunable is declared: its name, default, description and bound together (as PDAL's
//! `addArgs`), so that a config file is checked against the same declaration its defaults and its
//! documentation come from. [`section!`] declares one section of [`super::Config`].

use std::fmt;

/// The values a tunable may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// Any value of its type (seeds, salts).
    Any,
    /// Greater than zero and finite.
    Positive,
    /// Zero or more, finite.
    NonNegative,
    /// Between 0 and 1 (0 excluded, 1 included): a share, a fraction, a quantile, a cosine.
    Share,
    /// Between two directions of a plate or a member: above 0° and below 90°. One outside (or
    /// NaN, which every comparison fails) would silently keep or drop every point.
    Angle,
    /// A count of at least this many.
    AtLeast(u64),
    /// From the first to the second, both included: a size or a count whose extremes would make a
    /// run allocate without bound or never end (a cell of a micrometre, a margin of a kilometre).
    Between(f64, f64),
    /// A section of its own: each of its tunables has its bound.
    Section,
}

impl Bound {
    fn holds(self, v: f64) -> bool {
        match self {
            Bound::Any | Bound::Section => true,
            Bound::Positive => v > 0.0 && v.is_finite(),
            Bound::NonNegative => v >= 0.0 && v.is_finite(),
            Bound::Share => v > 0.0 && v <= 1.0,
            Bound::Angle => v > 0.0 && v < 90.0,
            Bound::AtLeast(n) => v >= n as f64,
            Bound::Between(lo, hi) => v >= lo && v <= hi,
        }
    }

    /// What the bound asks of the tunable `key`, in words ("a positive number of metres"); the unit
    /// comes from the name's suffix, as every tunable's name carries it.
    pub fn describe(self, key: &str) -> String {
        let unit = if key.ends_with("_m2") {
            " of square metres"
        } else if key.ends_with("_m") {
            " of metres"
        } else {
            ""
        };
        match self {
            Bound::Any | Bound::Section => "any value".into(),
            Bound::Positive => format!("a positive number{unit}"),
            Bound::NonNegative => format!("a number{unit} of at least 0"),
            Bound::Share => "a share above 0 and at most 1".into(),
            Bound::Angle => "an angle between 0 and 90 degrees".into(),
            Bound::AtLeast(n) => format!("a whole number of at least {n}"),
            Bound::Between(lo, hi) => format!("a number{unit} from {lo} to {hi}"),
        }
    }
}

/// A config value outside its bound, or two that contradict each other.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    /// The tunable, by its path in the config file (`ransac.inlier_distance_m`).
    pub key: String,
    /// What it must be, in words.
    pub must_be: String,
    /// What the config gave.
    pub got: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} must be {} (got {})",
            self.key, self.must_be, self.got
        )
    }
}

impl std::error::Error for ConfigError {}

/// One tunable as declared: for `tankseg config`, and for tests that every default holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    pub key: String,
    /// Its default, as a config file writes it.
    pub default: String,
    pub bound: Bound,
    /// Its doc comment: what it does, and the source of its default.
    pub description: String,
}

/// A value that can be checked against its bound: numbers, optional numbers, and sections.
pub trait Tunable {
    fn check(&self, key: &str, bound: Bound) -> Result<(), ConfigError>;
    /// Adds this tunable's parameters (one, or a section's every one) under `key`.
    fn parameters(&self, key: &str, bound: Bound, description: &str, out: &mut Vec<Parameter>);
}

macro_rules! number {
    ($($t:ty),*) => {$(
        impl Tunable for $t {
            fn check(&self, key: &str, bound: Bound) -> Result<(), ConfigError> {
                // As written (0.01, not the 0.0099999998 of an f32 widened): a value at the end
                // of its range is inside it.
                let v: f64 = self.to_string().parse().unwrap_or(*self as f64);
                if bound.holds(v) {
                    Ok(())
                } else {
                    Err(ConfigError {
                        key: key.into(),
                        must_be: bound.describe(key),
                        got: self.to_string(),
                    })
                }
            }

            fn parameters(&self, key: &str, bound: Bound, description: &str, out: &mut Vec<Parameter>) {
                out.push(Parameter {
                    key: key.into(),
                    default: self.to_string(),
                    bound,
                    description: description.into(),
                });
            }
        }
    )*};
}
number!(f32, f64, usize, u32, u64);

/// An optional number: absent, or within its bound.
impl Tunable for Option<f32> {
    fn check(&self, key: &str, bound: Bound) -> Result<(), ConfigError> {
        self.map_or(Ok(()), |v| v.check(key, bound))
    }

    fn parameters(&self, key: &str, bound: Bound, description: &str, out: &mut Vec<Parameter>) {
        out.push(Parameter {
            key: key.into(),
            default: self.map_or("null".into(), |v| v.to_string()),
            bound,
            description: description.into(),
        });
    }
}

/// A value named by its key (an axis, a unit).
pub trait Keyed: std::fmt::Display {}
impl Keyed for crate::Axis {}
impl Keyed for crate::Units {}

/// An optional choice (`frame.up`, `frame.units`): any, or absent (found from the structure).
impl<T: Keyed> Tunable for Option<T> {
    fn check(&self, _: &str, _: Bound) -> Result<(), ConfigError> {
        Ok(())
    }

    fn parameters(&self, key: &str, bound: Bound, description: &str, out: &mut Vec<Parameter>) {
        out.push(Parameter {
            key: key.into(),
            default: self.as_ref().map_or("null".into(), |a| format!("\"{a}\"")),
            bound,
            description: description.into(),
        });
    }
}

/// The path of `field` in `section` ("" at the top).
pub fn key_of(section: &str, field: &str) -> String {
    if section.is_empty() {
        field.into()
    } else {
        format!("{section}.{field}")
    }
}

/// Declares one section of the config: a struct whose every field is written
/// `name: type = default, bound;` under its doc comment. It gives the struct (with serde's
/// defaults and no unknown fields), its `Default`, and its [`Tunable`] impl, which checks each field
/// against its bound and lists them.
macro_rules! section {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(
                $(#[doc = $doc:literal])*
                $field:ident : $ty:ty = $default:expr, $bound:expr;
            )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct $name {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        impl Default for $name {
            fn default() -> Self {
                $name { $( $field: $default, )* }
            }
        }

        impl $crate::config::bounds::Tunable for $name {
            fn check(
                &self,
                key: &str,
                _: $crate::config::bounds::Bound,
            ) -> Result<(), $crate::config::bounds::ConfigError> {
                #[allow(unused_imports)]
                use $crate::config::bounds::Bound::*;
                $(
                    $crate::config::bounds::Tunable::check(
                        &self.$field,
                        &$crate::config::bounds::key_of(key, stringify!($field)),
                        $bound,
                    )?;
                )*
                Ok(())
            }

            fn parameters(
                &self,
                key: &str,
                _: $crate::config::bounds::Bound,
                _: &str,
                out: &mut Vec<$crate::config::bounds::Parameter>,
            ) {
                #[allow(unused_imports)]
                use $crate::config::bounds::Bound::*;
                $(
                    $crate::config::bounds::Tunable::parameters(
                        &self.$field,
                        &$crate::config::bounds::key_of(key, stringify!($field)),
                        $bound,
                        $crate::config::bounds::doc_text(&[$($doc),*]).as_str(),
                        out,
                    );
                )*
            }
        }
    };
}
pub(crate) use section;

/// A doc comment's lines as one paragraph.
pub fn doc_text(lines: &[&str]) -> String {
    lines.iter().map(|l| l.trim()).collect::<Vec<_>>().join(" ")
}
