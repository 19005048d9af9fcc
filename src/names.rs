//! The one spelling of every name-keyed enum (`BrdfKind`, `ParamName`, `Strategy`,
//! `PlanMode`): `strum` derives the snake_case names from the variants
//! (`#[strum(serialize_all = "snake_case")]`), and suite files, CLI flags, JSON and
//! reports all go through [`Named`], so an unknown name is an error listing the valid ones.

use crate::{Error, Result};

/// An enum known by name: implemented by `named!` on top of strum's derives.
pub trait Named: Copy + PartialEq + 'static + strum::VariantArray + Into<&'static str> {
    /// What the names are names of, for errors (`BRDF`, `strategy`).
    const WHAT: &'static str;

    /// The variant's name.
    fn name(self) -> &'static str {
        self.into()
    }

    /// Every valid name, in declaration order.
    fn names() -> Vec<&'static str> {
        Self::VARIANTS.iter().map(|v| v.name()).collect()
    }

    /// The variant called `s`, if any.
    fn find(s: &str) -> Option<Self> {
        Self::VARIANTS.iter().copied().find(|v| v.name() == s)
    }

    /// The variant called `s`; the error lists the valid names.
    fn parse(s: &str) -> Result<Self> {
        Self::find(s).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "unknown {} '{s}'; known: {}",
                Self::WHAT,
                Self::names().join(", ")
            ))
        })
    }
}

/// Implements [`Named`] (with `WHAT`), `Display`, `FromStr` and serde's traits by name
/// for an enum that derives `strum::IntoStaticStr` and `strum::VariantArray`.
#[macro_export]
macro_rules! named {
    ($t:ty, $what:literal) => {
        impl $crate::names::Named for $t {
            const WHAT: &'static str = $what;
        }
        impl ::std::fmt::Display for $t {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str($crate::names::Named::name(*self))
            }
        }
        impl ::std::str::FromStr for $t {
            type Err = $crate::Error;
            fn from_str(s: &str) -> $crate::Result<Self> {
                <$t as $crate::names::Named>::parse(s)
            }
        }
        impl ::serde::Serialize for $t {
            fn serialize<S: ::serde::Serializer>(
                &self,
                s: S,
            ) -> ::std::result::Result<S::Ok, S::Error> {
                s.serialize_str($crate::names::Named::name(*self))
            }
        }
        impl<'de> ::serde::Deserialize<'de> for $t {
            fn deserialize<D: ::serde::Deserializer<'de>>(
                d: D,
            ) -> ::std::result::Result<Self, D::Error> {
                let s = <::std::string::String as ::serde::Deserialize>::deserialize(d)?;
                <$t as $crate::names::Named>::parse(&s).map_err(::serde::de::Error::custom)
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::Named;
    use crate::brdf::{BrdfKind, ParamName};
    use crate::pass::environment::Strategy;
    use crate::plan::PlanMode;

    /// The spellings every suite file, flag and results.json already uses.
    #[test]
    fn names_are_the_documented_spellings() {
        assert_eq!(
            BrdfKind::names(),
            [
                "lambert",
                "phong",
                "blinn_phong",
                "banks",
                "ward",
                "ward_gmd",
                "ashikhmin_shirley",
                "ggx_aniso",
                "factorized"
            ]
        );
        assert_eq!(
            ParamName::names(),
            ["kd", "ks", "n", "alpha_x", "alpha_y", "nu", "nv", "rd", "rs", "f0"]
        );
        assert_eq!(
            Strategy::names(),
            [
                "prefiltered",
                "grid",
                "mc",
                "fis",
                "fis_aniso",
                "fis_shared",
                "mis",
                "mis_alias",
                "split",
                "split_table",
                "reference",
                "fis_baseline",
                "mis_guided"
            ]
        );
        assert_eq!(PlanMode::names(), ["uber", "planned"]);
    }

    #[test]
    fn unknown_names_list_the_valid_ones() {
        let e = Strategy::parse("fsi").unwrap_err().to_string();
        assert!(e.contains("unknown strategy 'fsi'"), "{e}");
        assert!(
            e.contains("prefiltered, grid, mc, fis, fis_aniso, fis_shared, mis, mis_alias, split, split_table, reference"),
            "{e}"
        );
        let e = serde_json::from_str::<BrdfKind>("\"ggx\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown BRDF 'ggx'") && e.contains("ggx_aniso"),
            "{e}"
        );
        let e = "fast".parse::<PlanMode>().unwrap_err().to_string();
        assert!(
            e.contains("unknown plan 'fast'; known: uber, planned"),
            "{e}"
        );
    }

    #[test]
    fn json_round_trips_by_name() {
        for s in <Strategy as strum::VariantArray>::VARIANTS {
            let j = serde_json::to_string(s).unwrap();
            assert_eq!(j, format!("\"{}\"", s.name()));
            assert_eq!(serde_json::from_str::<Strategy>(&j).unwrap(), *s);
        }
    }
}
