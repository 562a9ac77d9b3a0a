//! The registry: one row per contact part, one list per part kind. Each row makes the
//! kind's enum variant, its scene-file name (the allowed values of `contact.normal`,
//! `contact.damping_model`, `contact.tangential` and `contact.rolling`), and an arm in
//! every dispatch method listed under the kind, each an exhaustive match calling the
//! part's own function. Nothing outside the part files and these rows matches on a part,
//! so a row is the only edit a new part needs besides its own file. Every kind's parts
//! own a typed law (`Part::Law`, their coefficients): the rows also make the kind's law
//! enum ([`ElasticLaw`], [`DampingLaw`], [`TangentialLaw`], [`RollingLaw`]) and the
//! dispatch of the methods on it.

use super::damping::DampingPart;
use super::elastic::ElasticPart;
use super::raw::RawContact;
use super::rolling::RollingPart;
use super::tangential::{TangentialCoefficients, TangentialPart, TangentialStep};
use super::{ContactGeometry, ContactLaw, FlatLaw, PartsLaw};
use crate::defaults::KeyDoc;
use serde::{Deserialize, Serialize};

/// Generates a part enum from its rows: the variants, their scene-file names and one
/// exhaustive dispatch method per listed function of the part trait (`fn f(self, args)`
/// calls `<Part as Trait>::f(args)`). A row may carry attributes (`#[cfg(test)]`).
macro_rules! registry {
    // A kind whose parts own a typed law (`Part::Law`): the rows also make `$law`, the
    // enum of the parts' laws, one variant per row holding that part's law; `build`
    // lists the part functions that make a law (`fn f(self, args)` on the kind returns
    // the `$law` variant of the part's result), and `law` the functions that take one
    // (`fn g(&self, args)` on `$law` calls `<Part as Trait>::g(law, args)`).
    (
        $(#[$doc:meta])*
        $kind:ident: $part:ident => $law:ident $rows:tt
        dispatch { $(fn $f:ident($($a:ident: $t:ty),*) -> $r:ty;)* }
        build { $(fn $b:ident($($ba:ident: $bt:ty),*);)* }
        law { $(fn $g:ident($($ga:ident: $gt:ty),*) -> $gr:ty;)* }
    ) => {
        registry!($(#[$doc])* $kind: $part $rows dispatch { $(fn $f($($a: $t),*) -> $r;)* });
        registry!(@law $kind $part $law $rows);
        impl $kind {
            $(registry!(@build $kind $part $law $rows $b ($($ba: $bt),*));)*
        }
        impl $law {
            $(registry!(@lawfn $part $law $rows $g ($($ga: $gt),*) -> $gr);)*
        }
    };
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
    (@law $kind:ident $part:ident $law:ident
        { $($(#[$attr:meta])* $variant:ident => $imp:ty,)* }) => {
        #[doc = concat!("A resolved law's [`", stringify!($kind), "`] part: the part and its own coefficients.")]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum $law {
            $($(#[$attr])* $variant(<$imp as $part>::Law),)*
        }
        impl $law {
            /// Which part this is.
            pub fn part(&self) -> $kind {
                match self {
                    $($(#[$attr])* $law::$variant(_) => $kind::$variant,)*
                }
            }
        }
    };
    (@build $kind:ident $part:ident $law:ident $rows:tt $b:ident ($($ba:ident: $bt:ty),*)) => {
        pub fn $b(self, $($ba: $bt),*) -> $law {
            registry!(@buildmatch self $kind $part $law $rows $b ($($ba),*))
        }
    };
    (@buildmatch $self:ident $kind:ident $part:ident $law:ident
        { $($(#[$attr:meta])* $variant:ident => $imp:ty,)* } $b:ident $args:tt) => {
        match $self {
            $($(#[$attr])* $kind::$variant => $law::$variant(<$imp as $part>::$b $args),)*
        }
    };
    (@lawfn $part:ident $law:ident $rows:tt $g:ident ($($ga:ident: $gt:ty),*) -> $gr:ty) => {
        #[inline(always)]
        pub fn $g(&self, $($ga: $gt),*) -> $gr {
            registry!(@lawmatch self $part $law $rows $g ($($ga),*))
        }
    };
    (@lawmatch $self:ident $part:ident $law:ident
        { $($(#[$attr:meta])* $variant:ident => $imp:ty,)* } $g:ident $args:tt) => {
        match $self {
            $($(#[$attr])* $law::$variant(l) => registry!(@call $imp, $part, $g, l, $args),)*
        }
    };
    (@call $imp:ty, $part:ident, $g:ident, $l:ident, ($($ga:ident),*)) => {
        <$imp as $part>::$g($l $(, $ga)*)
    };
}

// Registration: one row per part.

registry! {
    /// The normal elastic part of a law.
    Elastic: ElasticPart => ElasticLaw {
        Linear => super::linear::LinearSpring,
        Hertz => super::hertz::HertzSpring,
    }
    dispatch {
        fn force(k: f64, g: &ContactGeometry) -> (f64, f64, f64);
        fn size_scale(s_r: f64) -> f64;
        fn contact_time_scale(s_m: f64, s_k: f64) -> f64;
        fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)>;
        fn hint() -> &'static str;
        fn docs() -> &'static [KeyDoc];
    }
    build {
        fn of_flat(f: &FlatLaw);
    }
    law {
        fn stiffness() -> f64;
        fn secant_stiffness() -> f64;
        fn impact(contact: &ContactLaw, v: f64) -> Option<(f64, f64)>;
        fn describe(contact: &ContactLaw, dt: f64) -> String;
        fn tangent_stiffness(ratio: f64) -> String;
        fn flat(f: FlatLaw) -> FlatLaw;
    }
}

registry! {
    /// The normal damping part of a law.
    Damping: DampingPart => DampingLaw {
        Viscous => super::viscous::Viscous,
        Tsuji => super::tsuji::Tsuji,
        Viscoelastic => super::viscoelastic::Viscoelastic,
        #[cfg(test)]
        Example => super::damping::example::Example,
    }
    dispatch {
        fn force(c: f64, g: &ContactGeometry, v_n: f64) -> f64;
        fn size_scale(s_m: f64, s_k: f64) -> f64;
        fn partners() -> &'static [Elastic];
        fn title() -> &'static str;
        fn hertz() -> Option<super::damping::HertzDamping>;
        fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)>;
        fn docs() -> &'static [KeyDoc];
        fn summary() -> &'static str;
    }
    build {
        fn of_flat(f: &FlatLaw);
        fn of_coefficient(c: f64, m_eff: f64);
    }
    law {
        fn coefficient(m_eff: f64) -> f64;
        fn equivalent_damping(t_c: f64, e: f64) -> f64;
        fn describe(contact: &ContactLaw) -> (&'static str, f64);
        fn flat(f: FlatLaw) -> FlatLaw;
    }
}

registry! {
    /// The tangential part of a law.
    Tangential: TangentialPart => TangentialLaw {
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
            g: &ContactGeometry,
            v_t: [f64; 3],
            history: &mut [f64; 3]
        ) -> TangentialStep;
        fn docs() -> &'static [KeyDoc];
    }
    build {
        fn law(c: TangentialCoefficients);
    }
    law {
        fn coefficients() -> TangentialCoefficients;
        fn acts() -> bool;
        fn describe(contact: &ContactLaw) -> String;
    }
}

registry! {
    /// The rolling-resistance part of a law.
    Rolling: RollingPart => RollingLaw {
        None => super::rolling::NoRolling,
        ConstantTorque => super::rolling::ConstantTorque,
        Viscous => super::rolling::ViscousRolling,
    }
    dispatch {
        fn torque(c: f64, f_n: f64, w: [f64; 3]) -> [f64; 3];
        fn size_scale(s_m: f64, s_r: f64) -> f64;
        fn key(ct: &RawContact) -> Option<(&'static str, Option<f64>)>;
        fn docs() -> &'static [KeyDoc];
    }
    build {
        fn calibrate(value: f64, m_eff: f64, r_eff: f64);
        fn of_coefficient(c: f64);
    }
    law {
        fn coefficient() -> f64;
    }
}
