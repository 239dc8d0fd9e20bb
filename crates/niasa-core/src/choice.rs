//! Unit enums the public API names by strings (a feedforward timing, a reset mode, a drive),
//! each declared once with its names by `choice!`: the declaration generates the enum, its
//! `parse` (whose error names the parameter and lists the choices) and, with the `serde`
//! feature, deserialisation from the name.

/// Declares a named unit enum (see the module documentation): `Variant = "name"` pairs, in
/// the order the error lists them, and the parameter that holds the choice.
macro_rules! choice {
    (
        $(#[$meta:meta])*
        pub enum $choice:ident for $param:literal {
            $( $(#[$variant_meta:meta])* $variant:ident = $name:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(try_from = "String"))]
        pub enum $choice {
            $( $(#[$variant_meta])* $variant, )+
        }

        impl $choice {
            #[doc = concat!("The choice named `name`:", $(" `\"", $name, "\"`",)+ ".")]
            pub fn parse(name: &str) -> $crate::error::Result<Self> {
                match name {
                    $( $name => Ok(Self::$variant), )+
                    other => Err($crate::error::NiasaError::Inconsistent {
                        name: $param,
                        reason: format!(
                            "{other:?} is not one of {}",
                            [$( concat!("\"", $name, "\"") ),+].join(", ")
                        ),
                    }),
                }
            }
        }

        #[cfg(feature = "serde")]
        impl TryFrom<String> for $choice {
            type Error = $crate::error::NiasaError;

            fn try_from(name: String) -> $crate::error::Result<Self> {
                Self::parse(&name)
            }
        }
    };
}

pub(crate) use choice;
