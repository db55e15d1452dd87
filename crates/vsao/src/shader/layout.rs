//! The Rust side's description of a struct that shaders declare ([`SharedStruct`]): the WGSL
//! declaration is generated from it, and its layout is checked against the Rust struct's.

/// A `#[repr(C)]` struct that shaders declare, described on the Rust side ([`shared_struct!`]):
/// its WGSL name and its fields in order, each with its WGSL type and its offset and size in the
/// Rust struct.
///
/// [`shared_struct!`]: crate::shared_struct
#[doc(hidden)]
#[derive(Clone, Debug)]
pub struct SharedStruct {
    /// The struct's name in WGSL.
    pub name: &'static str,
    /// The Rust struct's name, for the declaration's comment and for messages.
    pub rust: &'static str,
    /// `size_of` the Rust struct.
    pub size: usize,
    pub fields: Vec<SharedField>,
}

/// One field of a [`SharedStruct`]: the same name in Rust and in WGSL.
#[doc(hidden)]
#[derive(Clone, Debug)]
pub struct SharedField {
    pub name: &'static str,
    pub wgsl_type: &'static str,
    /// `offset_of` and `size_of` the field in the Rust struct.
    pub offset: usize,
    pub size: usize,
}

impl SharedStruct {
    /// The struct's WGSL declaration.
    pub fn wgsl(&self) -> String {
        let mut out = format!("// `{}` on the host (generated from its shared_struct! description).\nstruct {} {{\n", self.rust, self.name);
        for f in &self.fields {
            out.push_str(&format!("    {}: {},\n", f.name, f.wgsl_type));
        }
        out.push_str("}\n");
        out
    }

    /// Where the WGSL layout of `self`, as `module` (WGSL source that declares it) lays it out,
    /// differs from the Rust struct's, one line a difference: each field's name, offset and size,
    /// and the struct's size. The struct is also bound as a uniform, so that WGSL's uniform
    /// layout rules are checked too.
    pub fn layout_mismatches(&self, module: &str) -> Vec<String> {
        use wgpu::naga;
        let source = format!("{module}\n@group(0) @binding(0) var<uniform> layout_check: {};\n", self.name);
        let parsed = match naga::front::wgsl::parse_str(&source) {
            Ok(parsed) => parsed,
            Err(e) => return vec![format!("{}: {}", self.name, e.emit_to_string(&source))],
        };
        let mut out = Vec::new();
        let flags = naga::valid::ValidationFlags::all();
        if let Err(e) = naga::valid::Validator::new(flags, naga::valid::Capabilities::empty()).validate(&parsed) {
            out.push(format!("{}: {}", self.name, e.emit_to_string(&source)));
        }
        let mut layouter = naga::proc::Layouter::default();
        if let Err(e) = layouter.update(parsed.to_ctx()) {
            return vec![format!("{}: {e}", self.name)];
        }
        let Some((_, ty)) = parsed.types.iter().find(|(_, t)| t.name.as_deref() == Some(self.name)) else {
            return vec![format!("{}: no such WGSL struct", self.name)];
        };
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            return vec![format!("{}: not a struct in WGSL", self.name)];
        };
        if members.len() != self.fields.len() {
            out.push(format!("{}: {} fields in WGSL, {} in {}", self.name, members.len(), self.fields.len(), self.rust));
        }
        for (m, f) in members.iter().zip(&self.fields) {
            let wgsl = (m.name.as_deref().unwrap_or(""), m.offset as usize, layouter[m.ty].size as usize);
            if wgsl != (f.name, f.offset, f.size) {
                out.push(format!(
                    "{}.{}: at {} ({} bytes) in WGSL, {}.{} at {} ({} bytes)",
                    self.name, wgsl.0, wgsl.1, wgsl.2, self.rust, f.name, f.offset, f.size
                ));
            }
        }
        if *span as usize != self.size {
            out.push(format!("{}: {span} bytes in WGSL, {} in {}", self.name, self.size, self.rust));
        }
        out
    }
}

/// `size_of` the field that `field` projects to.
#[doc(hidden)]
pub fn field_size<S, F>(_field: fn(&S) -> &F) -> usize {
    std::mem::size_of::<F>()
}

/// A [`SharedStruct`] of a `#[repr(C)]` struct in scope:
/// `shared_struct!(RustStruct as WgslName { field: "wgsl type", … })`, every field of the Rust
/// struct, in order (one left out or misspelt does not compile; one out of order is a layout
/// mismatch).
#[doc(hidden)]
#[macro_export]
macro_rules! shared_struct {
    ($rust:ident as $name:ident { $($field:ident: $ty:literal),* $(,)? }) => {{
        // Names every field of the Rust struct: one left out does not compile.
        let _every_field = |v: $rust| {
            let $rust { $($field: _),* } = v;
        };
        $crate::SharedStruct {
            name: stringify!($name),
            rust: stringify!($rust),
            size: std::mem::size_of::<$rust>(),
            fields: vec![$($crate::SharedField {
                name: stringify!($field),
                wgsl_type: $ty,
                offset: std::mem::offset_of!($rust, $field),
                size: $crate::field_size(|s: &$rust| &s.$field),
            }),*],
        }
    }};
}
