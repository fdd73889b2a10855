//! Enumerated choices (a run's scenario, plant, criterion, ...): one macro, [`choice_enum!`],
//! writes the enum with its names once, and from those names its JSON form (serde), its
//! command-line form (clap's `ValueEnum`, with the `cli` feature) and its parameter kind
//! (the run-parameter table, [`crate::sim::params`]).

/// A choice among named values. `NAMES[i]` is the name of `ALL[i]`.
pub trait Choice: Copy + PartialEq + 'static {
    /// Every value, in the order of [`Choice::NAMES`].
    const ALL: &'static [Self];
    /// The names, as written in JSON, on the command line and in files.
    const NAMES: &'static [&'static str];

    /// The name of this value.
    fn name(self) -> &'static str {
        let i = Self::ALL
            .iter()
            .position(|v| *v == self)
            .expect("every value is in ALL");
        Self::NAMES[i]
    }

    /// The value of a name, if it is one.
    fn from_name(s: &str) -> Option<Self> {
        Self::NAMES.iter().position(|n| *n == s).map(|i| Self::ALL[i])
    }

    /// "a, b, c": for error messages.
    fn names_list() -> String {
        Self::NAMES.join(", ")
    }
}

/// `choice_enum! { /// doc  pub enum Name { /// doc  Variant = "name", ... } }` defines the
/// enum and implements [`Choice`], `as_str`, `parse`, serde (as its name) and, with the
/// `cli` feature, clap's `ValueEnum`.
#[macro_export]
macro_rules! choice_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $text:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $( $(#[$vmeta])* $variant ),+
        }

        impl $crate::choice::Choice for $name {
            const ALL: &'static [Self] = &[$($name::$variant),+];
            const NAMES: &'static [&'static str] = &[$($text),+];
        }

        impl $name {
            /// Every value.
            pub const ALL: [$name; [$($text),+].len()] = [$($name::$variant),+];

            /// The value's name (JSON, command line, files).
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $text),+
                }
            }

            /// The value of a name, if it is one.
            pub fn parse(s: &str) -> Option<Self> {
                <Self as $crate::choice::Choice>::from_name(s)
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = String;

            fn from_str(s: &str) -> Result<Self, String> {
                $name::parse(s).ok_or_else(|| {
                    format!("`{s}` is not one of: {}", <$name as $crate::choice::Choice>::names_list())
                })
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl ::serde::Serialize for $name {
            fn serialize<S: ::serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.as_str())
            }
        }

        impl<'de> ::serde::Deserialize<'de> for $name {
            fn deserialize<D: ::serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = <::std::borrow::Cow<'de, str> as ::serde::Deserialize>::deserialize(d)?;
                $name::parse(&s).ok_or_else(|| {
                    <D::Error as ::serde::de::Error>::custom(format!(
                        "`{s}` is not one of: {}",
                        <$name as $crate::choice::Choice>::names_list()
                    ))
                })
            }
        }

        #[cfg(feature = "cli")]
        impl ::clap::ValueEnum for $name {
            fn value_variants<'a>() -> &'a [Self] {
                <Self as $crate::choice::Choice>::ALL
            }

            fn to_possible_value(&self) -> Option<::clap::builder::PossibleValue> {
                Some(::clap::builder::PossibleValue::new(self.as_str()))
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::Choice;

    crate::choice_enum! {
        /// A test choice.
        pub enum Colour {
            /// Red.
            Red = "red",
            /// Light blue.
            LightBlue = "light-blue",
        }
    }

    #[test]
    fn names_and_values_map_both_ways() {
        for (v, n) in Colour::ALL.iter().zip(<Colour as Choice>::NAMES) {
            assert_eq!(v.as_str(), *n);
            assert_eq!(Colour::parse(n), Some(*v));
            assert_eq!(v.name(), *n);
        }
        assert_eq!(Colour::parse("green"), None);
    }

    #[test]
    fn serde_uses_the_names_and_refuses_others_listing_them() {
        assert_eq!(
            serde_json::to_string(&Colour::LightBlue).unwrap(),
            "\"light-blue\""
        );
        assert_eq!(serde_json::from_str::<Colour>("\"red\"").unwrap(), Colour::Red);
        let e = serde_json::from_str::<Colour>("\"green\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("red, light-blue"), "{e}");
    }
}
