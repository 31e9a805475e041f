//! Enums whose variants have names: command-line values, file keys, output labels.

/// A name that is none of an enum's variants.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{got}`: expected {}", list(.expected))]
pub struct ParseNameError {
    /// What was being named (`model`, `road`, ...).
    pub what: &'static str,
    /// The text given.
    pub got: String,
    /// The accepted names.
    pub expected: &'static [&'static str],
}

fn list(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => format!("`{one}`"),
        [init @ .., last] => format!(
            "{} or `{last}`",
            init.iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

#[doc(hidden)]
#[macro_export]
macro_rules! __named_unit {
    ($x:tt) => {
        ()
    };
}

/// Declares an enum whose variants each have a name, with `as_str`, `ALL`, `NAMES`,
/// `Display` and a case-insensitive `FromStr` whose error is a [`ParseNameError`]. Extra
/// spellings accepted on input follow the name after `|`.
///
/// ```
/// skidpad_core::named_enum! {
///     /// A road surface.
///     #[derive(Debug, Clone, Copy, PartialEq, Eq)]
///     pub enum Road: "road" {
///         /// Low friction.
///         Low = "lfr" | "low",
///         /// High friction.
///         High = "hfr" | "high",
///     }
/// }
/// assert_eq!("LOW".parse::<Road>(), Ok(Road::Low));
/// assert_eq!(Road::High.as_str(), "hfr");
/// assert_eq!(Road::ALL, [Road::Low, Road::High]);
/// let e = "wet".parse::<Road>().unwrap_err().to_string();
/// assert_eq!(e, "unknown road `wet`: expected `lfr` or `hfr`");
/// ```
#[macro_export]
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident : $what:literal {
            $(
                $(#[$vmeta:meta])*
                $variant:ident = $str:literal $(| $alias:literal)*
            ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $(
                $(#[$vmeta])*
                $variant,
            )+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: [$name; <[()]>::len(&[$($crate::__named_unit!($variant)),+])] =
                [$($name::$variant),+];
            /// The name of every variant, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($str),+];

            /// The variant's name, as on the command line and in outputs.
            pub const fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $str,)+
                }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $crate::ParseNameError;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                $(
                    if s.eq_ignore_ascii_case($str) $(|| s.eq_ignore_ascii_case($alias))* {
                        return Ok($name::$variant);
                    }
                )+
                Err($crate::ParseNameError {
                    what: $what,
                    got: s.to_string(),
                    expected: Self::NAMES,
                })
            }
        }
    };
}
