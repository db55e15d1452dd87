//! Every setting described once: its name, the [`Param`] an error about it names, the values it
//! takes, its help line and the methods it applies to. The CLI's flags, Python's keywords and the
//! viewer's controls are made from [`SETTINGS`], and [`super::Settings::validate`] checks each
//! field against its entry. A new setting is a field of [`super::Settings`], one entry here and
//! its use in a pass.

use super::choices::{name_list, DepthRange, Estimator, Method, Traversal, Voxelizer};
use super::{Settings, MAX_BINS, MAX_DENOISE, MAX_GUARD_BAND, MAX_HISTORY, MAX_LEVELS, MAX_SAMPLES, MAX_STEPS, MAX_TOP_UP, MIN_BINS};
use crate::error::{Error, Param, Result};

/// The values a setting takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A whole number in [min, max], a multiple of `multiple_of`.
    Integer { min: u32, max: u32, multiple_of: u32 },
    /// A number in `range`, in `unit`; with `auto`, also `auto` (`None` in [`Settings`]): the
    /// library's rule.
    Number { range: Range, unit: Unit, auto: bool },
    /// On or off.
    Switch,
    /// One of `names` (or an alias, which stands for the name beside it).
    Choice { names: &'static [&'static str], aliases: &'static [(&'static str, &'static str)] },
}

/// The numbers a [`Kind::Number`] accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// [min, max].
    Closed(f32, f32),
    /// Finite and greater than 0.
    Positive,
}

/// What a number measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// A ratio or a fraction: no unit.
    None,
    /// A length in the scene's units (a viewer scales its control by the scene's size).
    Scene,
}

/// A setting's value, as [`Setting::get`] gives it and [`Setting::set`] takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Integer(u32),
    Number(f32),
    /// The library's rule, for a [`Kind::Number`] with `auto`.
    Auto,
    Switch(bool),
    /// A [`Kind::Choice`]'s name.
    Choice(&'static str),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Integer(n) => write!(f, "{n}"),
            Value::Number(x) => write!(f, "{x}"),
            Value::Auto => f.write_str("auto"),
            Value::Switch(on) => f.write_str(if *on { "on" } else { "off" }),
            Value::Choice(name) => f.write_str(name),
        }
    }
}

/// The methods a setting changes the image of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Applies {
    /// Every method.
    All,
    /// The voxel methods, `vsao` and `vsao-full`.
    Voxels,
    /// The multiresolution method, `vsao`.
    Multires,
    /// The voxel methods with the exact traversal.
    Exact,
    /// The voxel methods with the paper's point stepping.
    Steps,
    /// The voxel methods and the visibility bitmask (`vbao`, `vbao-2layer`).
    VoxelsAndBitmask,
}

impl Applies {
    /// Whether a frame of `method`, traversing with `traversal`, reads the setting.
    pub fn to(self, method: Method, traversal: Traversal) -> bool {
        let voxels = method.uses_voxels();
        match self {
            Applies::All => true,
            Applies::Voxels => voxels,
            Applies::Multires => method == Method::Vsao,
            Applies::Exact => voxels && traversal == Traversal::Exact,
            Applies::Steps => voxels && traversal == Traversal::Steps,
            Applies::VoxelsAndBitmask => voxels || matches!(method, Method::Vbao | Method::Vbao2Layer),
        }
    }

    /// The methods, for help texts.
    pub fn label(self) -> &'static str {
        match self {
            Applies::All => "every method",
            Applies::Voxels => "vsao and vsao-full",
            Applies::Multires => "vsao",
            Applies::Exact => "vsao and vsao-full with the exact traversal",
            Applies::Steps => "vsao and vsao-full with --traversal steps",
            Applies::VoxelsAndBitmask => "vsao, vsao-full, vbao and vbao-2layer",
        }
    }
}

/// One setting: a field of [`Settings`], and how every front end names, reads and checks it.
#[derive(Clone, Copy)]
pub struct Setting {
    /// The setting, as an error names it; its name ([`Setting::name`]) is the `Param`'s.
    pub param: Param,
    pub kind: Kind,
    /// One line: what it does, its unit and range where the kind does not say.
    pub help: &'static str,
    pub applies: Applies,
    access: Access,
}

/// How a [`Setting`] reads and writes its field of [`Settings`] ([`access!`]).
#[derive(Clone, Copy)]
struct Access {
    get: fn(&Settings) -> Value,
    /// Called only with a value of the setting's kind ([`Setting::set`] checks it).
    set: fn(&mut Settings, Value),
}

/// The [`Access`] of a field by the kind of its value: `access!(bins: Integer)`,
/// `access!(traversal: Choice Traversal)`, `access!(guard_band: NumberOrAuto)` (an `Option`).
macro_rules! access {
    ($field:ident: Choice $ty:ident) => {
        Access {
            get: |s| Value::Choice(s.$field.name()),
            set: |s, v| {
                if let Value::Choice(name) = v {
                    s.$field = $ty::parse(name).unwrap_or(s.$field)
                }
            },
        }
    };
    ($field:ident: NumberOrAuto) => {
        Access {
            get: |s| s.$field.map_or(Value::Auto, Value::Number),
            set: |s, v| s.$field = if let Value::Number(x) = v { Some(x) } else { None },
        }
    };
    ($field:ident: $variant:ident) => {
        Access {
            get: |s| Value::$variant(s.$field),
            set: |s, v| {
                if let Value::$variant(x) = v {
                    s.$field = x
                }
            },
        }
    };
}

impl std::fmt::Debug for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Setting").field("name", &self.name()).field("kind", &self.kind).finish_non_exhaustive()
    }
}

impl Setting {
    /// The field's name ([`Param::name`]): Python's keyword; the CLI's flag is `--` and the name
    /// with `-` for `_`.
    pub fn name(&self) -> &'static str {
        self.param.name()
    }

    /// The CLI's flag, without the dashes: `guard-band` for `guard_band`.
    pub fn flag(&self) -> String {
        self.name().replace('_', "-")
    }

    /// The setting's value in `settings`.
    pub fn get(&self, settings: &Settings) -> Value {
        (self.access.get)(settings)
    }

    /// Sets the setting to `value` in `settings`, if `value` is of its kind (a range is checked
    /// by [`Settings::validate`], which sees the whole).
    pub fn set(&self, settings: &mut Settings, value: Value) -> Result<()> {
        let fits = match (self.kind, value) {
            (Kind::Integer { .. }, Value::Integer(_)) | (Kind::Number { .. }, Value::Number(_)) | (Kind::Switch, Value::Switch(_)) => true,
            (Kind::Number { auto, .. }, Value::Auto) => auto,
            (Kind::Choice { names, .. }, Value::Choice(name)) => names.contains(&name),
            _ => false,
        };
        if !fits {
            return Err(Error::invalid(self.param, format!("{value}: expected {}", self.expected())));
        }
        (self.access.set)(settings, value);
        Ok(())
    }

    /// The value `text` stands for, as a front end reads it: a number, `auto`, `on`/`off`
    /// (`true`/`false`), or a choice's name or alias.
    pub fn parse(&self, text: &str) -> Result<Value> {
        let bad = || Error::invalid(self.param, format!("{text}: expected {}", self.expected()));
        match self.kind {
            Kind::Integer { .. } => text.trim().parse().map(Value::Integer).map_err(|_| bad()),
            Kind::Number { auto, .. } => match text.trim() {
                "auto" if auto => Ok(Value::Auto),
                t => t.parse().map(Value::Number).map_err(|_| bad()),
            },
            Kind::Switch => match text {
                "on" | "true" => Ok(Value::Switch(true)),
                "off" | "false" => Ok(Value::Switch(false)),
                _ => Err(bad()),
            },
            Kind::Choice { names, aliases } => {
                let name = names.iter().find(|n| **n == text).or_else(|| aliases.iter().find(|(a, _)| *a == text).map(|(_, n)| n));
                name.map(|n| Value::Choice(n)).ok_or_else(bad)
            }
        }
    }

    /// What the setting accepts, for messages and help: "on or off", "a, b or c", "a number in
    /// [0, 1] or auto".
    pub fn expected(&self) -> String {
        match self.kind {
            Kind::Integer { min, max, multiple_of: 1 } => format!("an integer in [{min}, {max}]"),
            Kind::Integer { min, max, multiple_of } => format!("a multiple of {multiple_of} in [{min}, {max}]"),
            Kind::Number { range, unit, auto } => {
                let number = match (range, unit) {
                    (Range::Closed(lo, hi), _) => format!("a number in [{lo}, {hi}]"),
                    (Range::Positive, Unit::Scene) => "a length > 0 in scene units".to_string(),
                    (Range::Positive, Unit::None) => "a number > 0".to_string(),
                };
                if auto {
                    format!("{number} or auto")
                } else {
                    number
                }
            }
            Kind::Switch => "on or off".to_string(),
            Kind::Choice { names, .. } => name_list(names),
        }
    }

    /// Checks the setting's value in `settings` against its kind's range, with the message an
    /// out-of-range value gets.
    pub fn check(&self, settings: &Settings) -> Result<()> {
        let message = match (self.kind, self.get(settings)) {
            (Kind::Integer { min, max, multiple_of }, Value::Integer(n)) if !(min..=max).contains(&n) || n % multiple_of != 0 => {
                if multiple_of == 1 {
                    format!("{n} is outside [{min}, {max}]")
                } else {
                    format!("{n}: expected a multiple of {multiple_of} in [{min}, {max}]")
                }
            }
            (Kind::Number { range: Range::Closed(lo, hi), .. }, Value::Number(x)) if !(lo..=hi).contains(&x) => {
                format!("{x} is outside [{lo}, {hi}]")
            }
            (Kind::Number { range: Range::Positive, .. }, Value::Number(x)) if !(x.is_finite() && x > 0.0) => {
                format!("{x} must be a finite number > 0")
            }
            _ => return Ok(()),
        };
        Err(Error::invalid(self.param, message))
    }
}

/// The entry of the setting called `name`.
pub fn setting(name: &str) -> Option<&'static Setting> {
    SETTINGS.iter().find(|s| s.name() == name)
}

const fn choice(names: &'static [&'static str], aliases: &'static [(&'static str, &'static str)]) -> Kind {
    Kind::Choice { names, aliases }
}

const fn count(min: u32, max: u32) -> Kind {
    Kind::Integer { min, max, multiple_of: 1 }
}

const fn number(lo: f32, hi: f32) -> Kind {
    Kind::Number { range: Range::Closed(lo, hi), unit: Unit::None, auto: false }
}

/// Every setting, in the order front ends list them.
pub static SETTINGS: &[Setting] = &[
    Setting {
        param: Param::Bins,
        kind: Kind::Integer { min: MIN_BINS, max: MAX_BINS, multiple_of: 32 },
        help: "Depth bins per pixel (one 32-bit word a 32 bins); the paper uses 128 to 512",
        applies: Applies::Voxels,
        access: access!(bins: Integer),
    },
    Setting {
        param: Param::Samples,
        kind: count(1, MAX_SAMPLES),
        help: "Hemisphere directions per pixel; the paper uses 36",
        applies: Applies::All,
        access: access!(samples: Integer),
    },
    Setting {
        param: Param::Traversal,
        kind: choice(Traversal::NAMES, Traversal::ALIASES),
        help: "How a direction is tested: exact (the whole segment to the radius, through every voxel column it crosses) or steps (the paper's point stepping)",
        applies: Applies::Voxels,
        access: access!(traversal: Choice Traversal),
    },
    Setting {
        param: Param::Steps,
        kind: count(1, MAX_STEPS),
        help: "Points along each direction with the point stepping, at radii R·s/steps; the paper uses 2",
        applies: Applies::Steps,
        access: access!(steps: Integer),
    },
    Setting {
        param: Param::Radius,
        kind: Kind::Number { range: Range::Positive, unit: Unit::Scene, auto: false },
        help: "AO radius: occluders farther than this do not count (default: 8% of the scene's bounding-box diagonal)",
        applies: Applies::All,
        access: access!(radius: Number),
    },
    Setting {
        param: Param::Estimator,
        kind: choice(Estimator::NAMES, Estimator::ALIASES),
        help: "How a blocked direction counts: visibility (1) or area (eq. 8's face weights, the paper's)",
        applies: Applies::Voxels,
        access: access!(estimator: Choice Estimator),
    },
    Setting {
        param: Param::DepthRange,
        kind: choice(DepthRange::NAMES, DepthRange::ALIASES),
        help: "Where the bins go: view (the depths the view sees, widened by the radius), scene (the scene's depth range) or camera (near to far)",
        applies: Applies::Voxels,
        access: access!(depth_range: Choice DepthRange),
    },
    Setting {
        param: Param::Voxelizer,
        kind: choice(Voxelizer::NAMES, Voxelizer::ALIASES),
        help: "Voxelization variant: parity (one flip a fragment, then a resolve pass) or mask (each fragment flips every bin behind it); the same grid either way",
        applies: Applies::Voxels,
        access: access!(voxelizer: Choice Voxelizer),
    },
    Setting {
        param: Param::Seed,
        kind: count(0, u32::MAX),
        help: "Seed of the per-pixel sample pattern: a fixed seed gives the same image",
        applies: Applies::All,
        access: access!(seed: Integer),
    },
    Setting {
        param: Param::Levels,
        kind: count(1, MAX_LEVELS),
        help: "Multiresolution levels: level l is 1/2^l of the image a side; 1 computes every pixel",
        applies: Applies::Multires,
        access: access!(levels: Integer),
    },
    Setting {
        param: Param::CurvatureThreshold,
        kind: number(0.0, 1.0),
        help: "Concave curvature, times the radius, above which a texel is refined (§7.2); lower refines more",
        applies: Applies::Multires,
        access: access!(curvature_threshold: Number),
    },
    Setting {
        param: Param::DepthThreshold,
        kind: number(0.0, 1.0),
        help: "Relative depth jump between neighbouring pixels above which a texel is refined",
        applies: Applies::Multires,
        access: access!(depth_threshold: Number),
    },
    Setting {
        param: Param::SurfaceAware,
        kind: Kind::Switch,
        help: "Also refine at normal edges and upsample only within a surface (bilateral); off is the paper's",
        applies: Applies::Multires,
        access: access!(surface_aware: Switch),
    },
    Setting {
        param: Param::CoarseBlend,
        kind: number(0.0, 1.0),
        help: "Weight of the coarse level's result blended into a refined texel, against 1 for its own (§7.2)",
        applies: Applies::Multires,
        access: access!(coarse_blend: Number),
    },
    Setting {
        param: Param::Denoise,
        kind: count(0, MAX_DENOISE),
        help: "Passes of the edge-aware 3×3 denoiser over the AO; 0 is off",
        applies: Applies::All,
        access: access!(denoise: Integer),
    },
    Setting {
        param: Param::History,
        kind: count(0, MAX_HISTORY),
        help: "Frames of the reprojected history a moving camera keeps (a still one averages up to 64); 0: each frame from nothing",
        applies: Applies::All,
        access: access!(history: Integer),
    },
    Setting {
        param: Param::TopUp,
        kind: count(0, MAX_TOP_UP),
        help: "Directions traced again where the reprojected history holds fewer than a still image's (disocclusions, thin edges), with a history only; 0: none",
        applies: Applies::Voxels,
        access: access!(top_up: Integer),
    },
    Setting {
        param: Param::GuardBand,
        kind: Kind::Number { range: Range::Closed(0.0, MAX_GUARD_BAND), unit: Unit::None, auto: true },
        help: "How much wider than the image, a fraction of its size a side, the G-buffer and the voxels reach, so that geometry just off screen occludes; auto: none where the world grid answers, else the radius's reach, 10–35%",
        applies: Applies::All,
        access: access!(guard_band: NumberOrAuto),
    },
    Setting {
        param: Param::WorldGrid,
        kind: Kind::Switch,
        help: "Continue each direction that leaves the screen's voxels in a world-space grid of the whole scene, so that occluders out of view occlude",
        applies: Applies::Exact,
        access: access!(world_grid: Switch),
    },
    Setting {
        param: Param::NearField,
        kind: Kind::Switch,
        help: "First test each direction against the G-buffer's depths over its first pixels, so that surfaces nearer than a bin (a low step, a rim) occlude",
        applies: Applies::Exact,
        access: access!(near_field: Switch),
    },
    Setting {
        param: Param::WorldVoxel,
        kind: Kind::Number { range: Range::Positive, unit: Unit::Scene, auto: true },
        help: "The world grid's voxel edge, no larger than the radius; auto: a power of two near R/128, within 32 MiB",
        applies: Applies::Exact,
        access: access!(world_voxel: NumberOrAuto),
    },
    Setting {
        param: Param::Thickness,
        kind: Kind::Number { range: Range::Positive, unit: Unit::Scene, auto: true },
        help: "How thick a surface is taken to be along the view axis: vsao's shell behind an open sheet, vbao's occluder behind a depth sample; auto: 2 bins, a step or the depth change to the next pixel (vbao: R/4)",
        applies: Applies::VoxelsAndBitmask,
        access: access!(thickness: NumberOrAuto),
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_reads_back_what_it_was_set_to() {
        for entry in SETTINGS {
            let mut s = Settings::default();
            let probe = match entry.kind {
                Kind::Integer { min, multiple_of, .. } => Value::Integer(min.max(multiple_of)),
                Kind::Number { range: Range::Closed(_, hi), .. } => Value::Number(hi),
                Kind::Number { .. } => Value::Number(0.125),
                Kind::Switch => Value::Switch(!matches!(entry.get(&s), Value::Switch(true))),
                Kind::Choice { names, .. } => Value::Choice(names[names.len() - 1]),
            };
            entry.set(&mut s, probe).unwrap();
            assert_eq!(entry.get(&s), probe, "{}", entry.name());
            assert_ne!(s, Settings::default(), "{}: the probe is the default", entry.name());
            entry.check(&s).unwrap();
            assert_eq!(entry.parse(&probe.to_string()).unwrap(), probe, "{}", entry.name());
        }
    }

    #[test]
    fn names_are_unique_and_each_param_is_one_setting() {
        for (i, a) in SETTINGS.iter().enumerate() {
            for b in &SETTINGS[i + 1..] {
                assert!(a.name() != b.name() && a.param != b.param, "{} and {}", a.name(), b.name());
            }
        }
    }

    #[test]
    fn a_value_of_another_kind_is_refused_by_name() {
        let mut s = Settings::default();
        let e = setting("bins").unwrap().set(&mut s, Value::Switch(true)).unwrap_err().to_string();
        assert!(e.contains("`bins` on: expected a multiple of 32 in [32, 1024]"), "{e}");
        let e = setting("traversal").unwrap().parse("walk").unwrap_err().to_string();
        assert!(e.contains("`traversal` walk: expected exact or steps"), "{e}");
        assert_eq!(setting("depth_range").unwrap().parse("fit").unwrap(), Value::Choice("scene"));
        assert_eq!(setting("guard_band").unwrap().parse("auto").unwrap(), Value::Auto);
        assert!(setting("radius").unwrap().parse("auto").is_err());
    }
}
