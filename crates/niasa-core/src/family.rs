//! The one declaration mechanism of the model families ([`crate::friction::Friction`],
//! [`crate::control::Controller`]).
//!
//! A family is one enum with one arm per member, declared by a single `family!` invocation
//! listing `Variant(Type)` pairs. The invocation generates the enum, `From<Member>` for it, the
//! member's [`Member::KIND`] and reverse extraction ([`Member::from_family`]), the enum's
//! `kind()`, and a dispatch macro that matches the enum once and runs generic code on the
//! concrete member (compiled once per member, so the hot loop has no virtual call).

/// A member of the family enum `F`.
pub trait Member<F>: Sized + Into<F> {
    /// The member's name, as the Python layer spells it (its `kind`).
    const KIND: &'static str;

    /// The member inside `family`, if it is of this kind.
    fn from_family(family: &F) -> Option<Self>;
}

/// Declares a family enum (see the module documentation). `$d` is a literal `$`, for the
/// dispatch macro it defines; `$module` is the module that holds the enum, for the paths the
/// dispatch macro expands to.
macro_rules! family {
    (
        $d:tt
        $(#[$meta:meta])*
        pub enum $family:ident in $module:ident, dispatched by $with:ident, tagged by $tag:literal {
            $( $(#[$variant_meta:meta])* $variant:ident($member:ty) ),+ $(,)?
        }
    ) => {
        $crate::family::family! { $d
            $(#[$meta])*
            pub enum $family in $module, dispatched by $with {
                $( $(#[$variant_meta])* $variant($member), )+
            }
        }

        /// Read from a map whose first key is the tag naming the member, followed by the
        /// member's fields: streamed into the member's own declaration, never buffered (serde's
        /// internally tagged enums buffer every value to look for the tag, which costs time and
        /// code for every member and every deserializer).
        #[cfg(feature = "serde")]
        impl<'de> serde::Deserialize<'de> for $family {
            fn deserialize<D: serde::Deserializer<'de>>(
                deserializer: D,
            ) -> core::result::Result<Self, D::Error> {
                struct Tagged;

                impl<'de> serde::de::Visitor<'de> for Tagged {
                    type Value = $family;

                    fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                        f.write_str(concat!("a map whose first key is `", $tag, "`"))
                    }

                    fn visit_map<A: serde::de::MapAccess<'de>>(
                        self,
                        mut map: A,
                    ) -> core::result::Result<$family, A::Error> {
                        use serde::de::Error;
                        const KINDS: &[&str] = &[$( stringify!($variant) ),+];
                        match map.next_key::<std::borrow::Cow<'de, str>>()? {
                            Some(key) if key == $tag => {}
                            _ => return Err(A::Error::custom(concat!("the first key must be `", $tag, "`"))),
                        }
                        let kind = map.next_value::<std::borrow::Cow<'de, str>>()?;
                        let fields = serde::de::value::MapAccessDeserializer::new(map);
                        match &*kind {
                            $( stringify!($variant) => {
                                <$member as serde::Deserialize>::deserialize(fields).map($family::$variant)
                            } )+
                            other => Err(A::Error::unknown_variant(other, KINDS)),
                        }
                    }
                }

                deserializer.deserialize_map(Tagged)
            }
        }
    };
    (
        $d:tt
        $(#[$meta:meta])*
        pub enum $family:ident in $module:ident, dispatched by $with:ident {
            $( $(#[$variant_meta:meta])* $variant:ident($member:ty) ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        pub enum $family {
            $( $(#[$variant_meta])* $variant($member), )+
        }

        $(
            impl From<$member> for $family {
                #[inline(always)]
                fn from(m: $member) -> Self {
                    $family::$variant(m)
                }
            }

            impl $crate::family::Member<$family> for $member {
                const KIND: &'static str = stringify!($variant);

                #[inline]
                fn from_family(family: &$family) -> Option<Self> {
                    match family {
                        $family::$variant(m) => Some(*m),
                        #[allow(unreachable_patterns)]
                        _ => None,
                    }
                }
            }
        )+

        impl $family {
            /// The member's name, as the Python layer spells it (its `kind`).
            pub fn kind(&self) -> &'static str {
                match self {
                    $( $family::$variant(_) => stringify!($variant), )+
                }
            }
        }

        /// Runs `$body` with `$x` bound to the concrete member inside the family enum (one
        /// match, so that generic code over the member is compiled once per member).
        macro_rules! $with {
            ($d value:expr, |$d x:ident| $d body:expr) => {
                match $d value {
                    $( $crate::$module::$family::$variant($d x) => $d body, )+
                }
            };
        }
        #[allow(unused_imports)]
        pub(crate) use $with;
    };
}

pub(crate) use family;
