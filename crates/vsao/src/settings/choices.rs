//! The settings that take one of a few names, and the method and preset, each with its names in
//! one place: `name`, `parse`, `ALL` and `NAMES` come from the same list.

use crate::error::{Error, Param, Result};

/// `a, b or c`: the names a choice accepts, for messages.
pub(crate) fn name_list(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => (*one).to_string(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

/// An enum whose variants each have one name (and maybe aliases) in every front end: the CLI's
/// values, Python's strings and the viewer's menus.
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident for $param:ident {
            $($(#[$vmeta:meta])* $variant:ident = $text:literal $(| $alias:literal)*,)*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vmeta])* $variant,)*
        }

        impl $name {
            /// Every variant, in the order front ends list them.
            pub const ALL: &'static [$name] = &[$($name::$variant),*];
            /// Every variant's name, in the order of [`Self::ALL`].
            pub const NAMES: &'static [&'static str] = &[$($text),*];
            /// Names also accepted by [`Self::parse`], with the variant's name they stand for.
            pub const ALIASES: &'static [(&'static str, &'static str)] = &[$($(($alias, $text),)*)*];

            /// The variant's name in every front end.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $text,)*
                }
            }

            /// The variant called `s` (a name or an alias).
            pub fn parse(s: &str) -> Result<$name> {
                match s {
                    $($text $(| $alias)* => Ok($name::$variant),)*
                    _ => Err(Error::invalid(Param::$param, format!("{s}: expected {}", name_list(Self::NAMES)))),
                }
            }
        }
    };
}

named_enum! {
    /// Which AO technique a frame renders.
    pub enum Method for Method {
        /// Multiresolution VSAO (§7): occlusion computed coarse-to-fine where refinement marks it.
        Vsao = "vsao",
        /// VSAO at full resolution: occlusion computed for every pixel.
        VsaoFull = "vsao-full",
        /// Screen-space baseline: normal-oriented hemisphere SSAO with a range check, on VSAO's
        /// sample set. No voxelization.
        Ssao = "ssao",
        /// Screen-space baseline: horizon-based GTAO as XeGTAO computes it. No voxelization.
        Gtao = "gtao",
        /// Screen-space peer: visibility-bitmask AO (Therrien et al. 2023), cosine-weighted.
        /// No voxelization.
        Vbao = "vbao",
        /// VBAO over two depth layers: the G-buffer's and the nearest surface a gap behind it
        /// (Mara et al. 2016's deep G-buffer, from one more depth-only pass). No voxelization.
        Vbao2Layer = "vbao-2layer",
    }
}

impl Method {
    /// Whether the method reads the voxel grid (the screen-space baselines do not voxelize).
    pub fn uses_voxels(&self) -> bool {
        matches!(self, Method::Vsao | Method::VsaoFull)
    }

    /// Whether a frame of the method with `settings` continues its traversal in the world grid:
    /// a voxel method with the exact traversal and the grid on.
    pub fn uses_world_grid(&self, settings: &super::Settings) -> bool {
        self.uses_voxels() && settings.world_grid && settings.traversal == Traversal::Exact
    }
}

named_enum! {
    /// A named starting point for [`super::Settings`] ([`super::Settings::preset`]).
    pub enum Preset for Preset {
        /// [`super::Settings::low`].
        Low = "low",
        /// [`super::Settings::medium`].
        Medium = "medium",
        /// [`super::Settings::high`], the default.
        High = "high",
        /// [`super::Settings::ultra`].
        Ultra = "ultra",
        /// [`super::Settings::paper`].
        Paper = "paper",
        /// [`super::Settings::temporal`], for frames of a sequence.
        Temporal = "temporal",
    }
}

impl Preset {
    pub fn settings(&self) -> super::Settings {
        use super::Settings;
        match self {
            Preset::Low => Settings::low(),
            Preset::Medium => Settings::medium(),
            Preset::High => Settings::high(),
            Preset::Ultra => Settings::ultra(),
            Preset::Paper => Settings::paper(),
            Preset::Temporal => Settings::temporal(),
        }
    }
}

named_enum! {
    /// Where the depth bins go.
    pub enum DepthRange for DepthRange {
        /// Between the nearest and farthest depth the (guard-banded) view sees, widened by the
        /// radius, within the scene's fit: found on the GPU each frame. In an interior the view
        /// sees a fraction of, the bins go where the samples are.
        FitView = "view",
        /// Between the nearest and farthest view depth of the scene's bounding box (clamped to the
        /// camera's near and far): the same bin count, more of it on the geometry.
        FitScene = "scene" | "fit",
        /// Between the camera's near and far planes, as the paper does (§3).
        Camera = "camera",
    }
}

named_enum! {
    /// How the voxelization pass fills the grid; both give the same grid bit for bit.
    pub enum Voxelizer for Voxelizer {
        /// Each fragment XORs one bit at its bin and marks its word in the flip mask; a compute
        /// pass then turns the parity flips into occupancy with a running XOR along depth, over
        /// the words that hold flips. Two atomics per fragment.
        Parity = "parity",
        /// Eisemann & Décoret's mask: each fragment XORs ones from its bin to the far plane, up
        /// to bins/32 atomics per fragment, and one more on the occupied-word mask.
        Mask = "mask",
    }
}

named_enum! {
    /// How the occlusion pass tests a sample direction (see docs/estimator.md).
    pub enum Traversal for Traversal {
        /// The whole segment from the shaded point to R, through every voxel column it crosses
        /// (coarse to fine over the column pyramid): blocked exactly when it passes through an
        /// occupied voxel. The default.
        Exact = "exact",
        /// The paper's point stepping (§6): `steps` points at R·s/steps, one voxel looked up at
        /// each. Misses what lies between the points, so it is biased towards unoccluded.
        Steps = "steps",
    }
}

named_enum! {
    /// How an occupied voxel found by a sample turns into occlusion (see docs/estimator.md).
    pub enum Estimator for Estimator {
        /// Binary visibility: AO = 1 − hits / samples.
        Visibility = "visibility",
        /// The area form of the rendering equation over the voxel's faces (eq. 1–8), normalised
        /// to be consistent with ray-traced AO.
        Area = "area",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_to_its_variant() {
        for m in Method::ALL {
            assert_eq!(Method::parse(m.name()).unwrap(), *m);
        }
        for (alias, name) in DepthRange::ALIASES {
            assert_eq!(DepthRange::parse(alias).unwrap(), DepthRange::parse(name).unwrap());
        }
        let e = Traversal::parse("walk").unwrap_err().to_string();
        assert!(e.contains("`traversal` walk: expected exact or steps"), "{e}");
        assert_eq!(name_list(&["a", "b", "c"]), "a, b or c");
    }
}
