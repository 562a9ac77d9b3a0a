//! The registry: one row per contact part, one list per part kind. Each row makes the
//! kind's enum variant, its scene-file name (the allowed values of `contact.normal`,
//! `contact.damping_model`, `contact.tangential` and `contact.rolling`), and an arm in
//! every dispatch method listed under the kind, each an exhaustive match calling the
//! part's own function. Nothing outside the part files and these rows matches on a part,
//! so a row is the only edit a new part needs besides its own file.

use super::damping::DampingPart;
use super::elastic::ElasticPart;
use super::raw::RawContact;
use super::rolling::RollingPart;
use super::tangential::{TangentialPart, TangentialStep};
use super::{ContactLaw, Geometry, PartsLaw};
use crate::defaults::KeyDoc;
use serde::{Deserialize, Serialize};

/// Generates a part enum from its rows: the variants, their scene-file names and one
/// exhaustive dispatch method per listed function of the part trait (`fn f(self, args)`
/// calls `<Part as Trait>::f(args)`). A row may carry attributes (`#[cfg(test)]`).
macro_rules! registry {
    (
        $(#[$doc:meta])*
        $kind:ident: $part:ident $rows:tt
        dispatch { $(fn $f:ident($($a:ident: $t:ty),*) -> $r:ty;)* }
    ) => {
        registry!(@enum $(#[$doc])* $kind $part $rows);
        impl $kind {
            $(registry!(@fn $kind $part $rows $f ($($a: $t),*) -> $r);)*
        }
    };
    (@enum $(#[$doc:meta])* $kind:ident $part:ident
        { $($(#[$attr:meta])* $variant:ident => $imp:ty,)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
        pub enum $kind {
            $($(#[$attr])* $variant,)*
        }
        impl $kind {
            /// Every registered part, in registration order.
            pub const ALL: &'static [$kind] = &[$($(#[$attr])* $kind::$variant,)*];
            /// Their scene-file names, in the same order.
            pub const NAMES: &'static [&'static str] =
                &[$($(#[$attr])* <$imp as $part>::NAME,)*];
            pub fn name(self) -> &'static str {
                match self {
                    $($(#[$attr])* $kind::$variant => <$imp as $part>::NAME,)*
                }
            }
            pub fn from_name(name: &str) -> Option<Self> {
                Self::ALL.iter().copied().find(|p| p.name() == name)
            }
        }
    };
    (@fn $kind:ident $part:ident $rows:tt $f:ident ($($a:ident: $t:ty),*) -> $r:ty) => {
        #[inline(always)]
        pub fn $f(self, $($a: $t),*) -> $r {
            registry!(@match self $kind $part $rows $f ($($a),*))
        }
    };
    (@match $self:ident $kind:ident $part:ident
        { $($(#[$attr:meta])* $variant:ident => $imp:ty,)* } $f:ident $args:tt) => {
        match $self {
            $($(#[$attr])* $kind::$variant => <$imp as $part>::$f $args,)*
        }
    };
}

// Registration: one row per part.

registry! {
    /// The normal elastic part of a law.
    Elastic: ElasticPart {
        Linear => super::linear::LinearSpring,
        Hertz => super::hertz::HertzSpring,
    }
    dispatch {
        fn force(k: f64, g: &Geometry) -> (f64, f64, f64);
        fn stiffness(l: &ContactLaw) -> f64;
        fn impact(l: &ContactLaw, v: f64) -> Option<(f64, f64)>;
        fn describe(l: &ContactLaw, dt: f64) -> String;
        fn tangent_stiffness(l: &ContactLaw) -> String;
        fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)>;
        fn hint() -> &'static str;
        fn docs() -> &'static [KeyDoc];
    }
}

registry! {
    /// The normal damping part of a law.
    Damping: DampingPart {
        Viscous => super::viscous::Viscous,
        Tsuji => super::tsuji::Tsuji,
        Viscoelastic => super::viscoelastic::Viscoelastic,
        #[cfg(test)]
        Example => super::damping::example::Example,
    }
    dispatch {
        fn force(c: f64, g: &Geometry, v_n: f64) -> f64;
        fn partners() -> &'static [Elastic];
        fn title() -> &'static str;
        fn coefficient(l: &ContactLaw) -> f64;
        fn hertz() -> Option<super::damping::HertzDamping>;
        fn describe(l: &ContactLaw) -> (&'static str, f64);
        fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)>;
        fn docs() -> &'static [KeyDoc];
        fn summary() -> &'static str;
    }
}

registry! {
    /// The tangential part of a law.
    Tangential: TangentialPart {
        None => super::tangential::NoTangential,
        CoulombViscous => super::tangential::CoulombViscous,
        Spring => super::spring::Spring,
    }
    dispatch {
        fn spins() -> bool;
        fn history() -> bool;
        fn step(
            law: &PartsLaw,
            f_n: f64,
            stiffness: f64,
            g: &Geometry,
            v_t: [f64; 3],
            history: &mut [f64; 3]
        ) -> TangentialStep;
        fn docs() -> &'static [KeyDoc];
    }
}

registry! {
    /// The rolling-resistance part of a law.
    Rolling: RollingPart {
        None => super::rolling::NoRolling,
        ConstantTorque => super::rolling::ConstantTorque,
        Viscous => super::rolling::ViscousRolling,
    }
    dispatch {
        fn torque(c: f64, f_n: f64, w: [f64; 3]) -> [f64; 3];
        fn key(ct: &RawContact) -> Option<(&'static str, Option<f64>)>;
        fn coefficient(value: f64, m_eff: f64, r_eff: f64) -> f64;
        fn docs() -> &'static [KeyDoc];
    }
}
