//! Saved structs whose fields are written once: [`checked_serde!`] declares
//! the struct and its serde forms from one field list, and loading runs
//! the type's [`CheckedLoad::check_loaded`], the checks its constructor and
//! `load` promise, before a value exists for anyone to use.
//!
//! serde's `try_from = "Mirror"` needs the mirror written out field by
//! field beside the type, and `remote = "Self"` would add a public,
//! unchecked inherent `deserialize`; the macro writes the mirror itself,
//! inside the `Serialize` and `Deserialize` impls, where nothing else can
//! reach it.

/// What loading a [`checked_serde!`] struct checks.
pub(crate) trait CheckedLoad: Sized {
    /// What the saved form holds beside the fields (`()` where nothing):
    /// state such as replay memories that the value keeps inside its
    /// parts.
    type Extra;
    /// Why a saved form is refused; its `Display` becomes the serde
    /// error's message.
    type Error: std::fmt::Display;

    /// Checks a value just read, moving `extra` into it; an `Err` refuses
    /// the file.
    fn check_loaded(&mut self, extra: Self::Extra) -> Result<(), Self::Error>;
}

/// Declares a struct whose `Serialize` and `Deserialize` go through a
/// private mirror of its fields (named `saved`, which serde's messages
/// name): saving writes the fields in order, each with its `#[serde(…)]`
/// attributes (written after its docs), then the optional
/// `extra name: Type = function` (the function makes it from `&self`);
/// loading reads the same, builds the struct and runs its
/// [`CheckedLoad::check_loaded`] with the extra (or `()`).
macro_rules! checked_serde {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident saved $saved:ident {
            $(
                $(#[doc = $doc:literal])*
                $(#[serde $attr:tt])*
                $fvis:vis $field:ident : $ty:ty
            ),+ $(,)?
        }
        $(
            extra
            $(#[doc = $xdoc:literal])*
            $(#[serde $xattr:tt])*
            $xfield:ident : $xty:ty = $make:path;
        )?
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $( $(#[doc = $doc])* $fvis $field: $ty, )+
        }

        impl serde::Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                #[derive(serde::Serialize)]
                struct $saved<'a> {
                    $( $(#[serde $attr])* $field: &'a $ty, )+
                    $( $(#[doc = $xdoc])* $(#[serde $xattr])* $xfield: $xty, )?
                }
                serde::Serialize::serialize(
                    &$saved {
                        $( $field: &self.$field, )+
                        $( $xfield: $make(self), )?
                    },
                    serializer,
                )
            }
        }

        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                #[derive(serde::Deserialize)]
                struct $saved {
                    $( $(#[serde $attr])* $field: $ty, )+
                    $( $(#[serde $xattr])* $xfield: $xty, )?
                }
                let saved = <$saved as serde::Deserialize>::deserialize(deserializer)?;
                let mut value = $name { $( $field: saved.$field, )+ };
                $crate::checked_serde::CheckedLoad::check_loaded(
                    &mut value,
                    $crate::checked_serde::checked_serde!(@extra saved $($xfield)?),
                )
                .map_err(serde::de::Error::custom)?;
                Ok(value)
            }
        }
    };
    (@extra $saved:ident $xfield:ident) => { $saved.$xfield };
    (@extra $saved:ident) => { () };
}

pub(crate) use checked_serde;
