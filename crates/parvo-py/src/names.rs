//! The library's enums by the names of the scene format, and the name lists
//! the module exports (Python never hard-codes them).

use crate::errors::value_err;
use parvo::{ColorSpace, DebugView, Filter, LoadOptions, MipKernel, SampleFormat, Wrap};
use pyo3::PyResult;

/// The names of `all`, in order.
pub(crate) fn names<T: Copy>(all: &[T], name: fn(T) -> &'static str) -> Vec<&'static str> {
    all.iter().map(|&x| name(x)).collect()
}

/// `found`, what `name` stands for, or the error "WHAT `NAME`: expected
/// one of" the names of `all`.
fn one_of<T: Copy>(
    what: &str,
    name: &str,
    found: Option<T>,
    all: &[T],
    name_of: fn(T) -> &'static str,
) -> PyResult<T> {
    found.ok_or_else(|| {
        value_err(format!(
            "{what} `{name}`: expected one of {}",
            names(all, name_of).join(", ")
        ))
    })
}

/// A texture filter by name.
pub(crate) fn filter_of(name: &str) -> PyResult<Filter> {
    one_of(
        "filter",
        name,
        Filter::from_name(name),
        &Filter::ALL,
        Filter::name,
    )
}

/// A wrap mode by name.
pub(crate) fn wrap_of(name: &str) -> PyResult<Wrap> {
    one_of("wrap", name, Wrap::from_name(name), &Wrap::ALL, Wrap::name)
}

/// A debug view by name; `None` is no view.
pub(crate) fn debug_view_of(name: Option<&str>) -> PyResult<DebugView> {
    match name {
        None => Ok(DebugView::Off),
        Some(name) => one_of(
            "debug",
            name,
            DebugView::from_name(name),
            &DebugView::ALL,
            DebugView::name,
        ),
    }
}

/// A mip kernel by name.
pub(crate) fn kernel_of(name: &str) -> PyResult<MipKernel> {
    match name {
        "box" => Ok(MipKernel::Box),
        "kaiser" => Ok(MipKernel::Kaiser),
        "lanczos" => Ok(MipKernel::Lanczos),
        _ => Err(value_err(format!(
            "kernel `{name}`: expected one of box, kaiser, lanczos"
        ))),
    }
}

/// The name of a mip kernel (as [`kernel_of`] takes it).
pub(crate) fn kernel_name(k: MipKernel) -> &'static str {
    match k {
        MipKernel::Box => "box",
        MipKernel::Kaiser => "kaiser",
        MipKernel::Lanczos => "lanczos",
    }
}

/// A colour space by name; `None` leaves the choice to the library.
pub(crate) fn color_space_of(name: Option<&str>) -> PyResult<Option<ColorSpace>> {
    match name {
        None => Ok(None),
        Some("srgb") => Ok(Some(ColorSpace::Srgb)),
        Some("linear") => Ok(Some(ColorSpace::Linear)),
        Some(other) => Err(value_err(format!(
            "color_space `{other}`: expected srgb or linear"
        ))),
    }
}

/// The image loader's options with the colour space named `color_space`.
pub(crate) fn load_options(color_space: Option<&str>) -> PyResult<LoadOptions> {
    Ok(LoadOptions {
        color_space: color_space_of(color_space)?,
        ..LoadOptions::default()
    })
}

/// "srgb" or "linear".
pub(crate) fn color_space_name(c: ColorSpace) -> &'static str {
    match c {
        ColorSpace::Srgb => "srgb",
        ColorSpace::Linear => "linear",
    }
}

/// The NumPy dtype name of a sample format.
pub(crate) fn format_name(f: SampleFormat) -> &'static str {
    match f {
        SampleFormat::U8 => "uint8",
        SampleFormat::U16 => "uint16",
        SampleFormat::F32 => "float32",
    }
}
