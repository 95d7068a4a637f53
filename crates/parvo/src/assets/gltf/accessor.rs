//! Accessors: typed, strided and sparse element data in buffer views, read
//! as f64 components with every length and offset checked against the
//! bytes present.

use super::loader::Loader;
use crate::error::{Error, Result};
use ::gltf as gl;

/// Largest number of components read from one accessor.
const MAX_COMPONENTS: usize = 1 << 28;
/// Largest element count of an accessor with no bufferView (zeros + sparse).
const MAX_UNBACKED_ELEMENTS: usize = 1 << 22;

impl Loader<'_> {
    /// Reads an accessor as f64 components (normalised integers mapped as
    /// the glTF spec says), `dims` per element.
    pub(super) fn read_accessor(&self, acc: &gl::Accessor, loc: &str) -> Result<(Vec<f64>, usize)> {
        let dims = acc.dimensions().multiplicity();
        let count = acc.count();
        let n = count
            .checked_mul(dims)
            .filter(|&n| n <= MAX_COMPONENTS)
            .ok_or_else(|| {
                Error::Limits(format!(
                    "{}: {loc}: {count} elements of {dims} components: more than {MAX_COMPONENTS}",
                    self.path.display()
                ))
            })?;
        let loc = format!("{loc} (accessors[{}])", acc.index());
        let ty = acc.data_type();
        let norm = acc.normalized();
        let mut out = Vec::new();
        if acc.view().is_none() {
            // All zeros (plus sparse values): nothing backs the claimed
            // count, so it is capped before anything is allocated.
            if count > MAX_UNBACKED_ELEMENTS {
                return Err(Error::Limits(format!(
                    "{}: {loc}: {count} elements without a bufferView (sparse or zero): \
                     more than the {MAX_UNBACKED_ELEMENTS} parvo accepts for such accessors",
                    self.path.display()
                )));
            }
            out = vec![0.0f64; n];
        }
        if let Some(view) = acc.view() {
            let elem = ty.size() * dims;
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(self.err(
                    &loc,
                    format!("byteStride {stride} is smaller than an element ({elem} bytes)"),
                ));
            }
            let data = self.view_bytes(&view, &loc)?;
            if count > 0 {
                let need = (count - 1)
                    .checked_mul(stride)
                    .and_then(|v| v.checked_add(elem))
                    .and_then(|v| v.checked_add(acc.offset()));
                if need.is_none_or(|need| need > data.len()) {
                    return Err(self.err(
                        &loc,
                        format!(
                            "{count} elements at offset {} with stride {stride} do not fit in the {} bytes of bufferViews[{}]",
                            acc.offset(),
                            data.len(),
                            view.index()
                        ),
                    ));
                }
            }
            // The view holds every element (checked above): allocate now.
            out = vec![0.0f64; n];
            for i in 0..count {
                let at = acc.offset() + i * stride;
                for c in 0..dims {
                    out[i * dims + c] = component(data, at + c * ty.size(), ty, norm);
                }
            }
        }
        if let Some(sparse) = acc.sparse() {
            let k = sparse.count();
            let idx = sparse.indices();
            let idx_ty = match idx.index_type() {
                gl::accessor::sparse::IndexType::U8 => gl::accessor::DataType::U8,
                gl::accessor::sparse::IndexType::U16 => gl::accessor::DataType::U16,
                gl::accessor::sparse::IndexType::U32 => gl::accessor::DataType::U32,
            };
            let idata = self.view_bytes(&idx.view(), &loc)?;
            let vals = sparse.values();
            let vdata = self.view_bytes(&vals.view(), &loc)?;
            let elem = ty.size() * dims;
            let fits = |data: &[u8], off: usize, size: usize| {
                k.checked_mul(size)
                    .and_then(|v| v.checked_add(off))
                    .is_some_and(|e| e <= data.len())
            };
            if !fits(idata, idx.offset(), idx_ty.size()) || !fits(vdata, vals.offset(), elem) {
                return Err(self.err(
                    &loc,
                    "sparse indices or values do not fit in their buffer views",
                ));
            }
            for j in 0..k {
                let i = component(idata, idx.offset() + j * idx_ty.size(), idx_ty, false) as usize;
                if i >= count {
                    return Err(self.err(
                        &loc,
                        format!("sparse index {i} is out of range (count {count})"),
                    ));
                }
                for c in 0..dims {
                    out[i * dims + c] =
                        component(vdata, vals.offset() + j * elem + c * ty.size(), ty, norm);
                }
            }
        }
        if out.iter().any(|v| !v.is_finite()) {
            return Err(self.err(&loc, "holds NaN or infinite numbers"));
        }
        Ok((out, dims))
    }

    pub(super) fn view_bytes(&self, view: &gl::buffer::View, loc: &str) -> Result<&[u8]> {
        let buf = &self.buffers[view.buffer().index()];
        view.offset()
            .checked_add(view.length())
            .and_then(|end| buf.get(view.offset()..end))
            .ok_or_else(|| {
                self.err(
                    loc,
                    format!(
                        "bufferViews[{}] (offset {}, length {}) lies outside buffers[{}] ({} bytes)",
                        view.index(),
                        view.offset(),
                        view.length(),
                        view.buffer().index(),
                        buf.len()
                    ),
                )
            })
    }
}

/// One component at byte `at` of `data`, normalised integers mapped to
/// [0, 1] or [−1, 1] as the glTF spec says.
fn component(data: &[u8], at: usize, ty: gl::accessor::DataType, normalized: bool) -> f64 {
    use gl::accessor::DataType as T;
    let b = |k: usize| data[at + k];
    match ty {
        T::I8 => {
            let v = b(0) as i8 as f64;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        T::U8 => {
            let v = b(0) as f64;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        T::I16 => {
            let v = i16::from_le_bytes([b(0), b(1)]) as f64;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        T::U16 => {
            let v = u16::from_le_bytes([b(0), b(1)]) as f64;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        T::U32 => {
            let v = u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f64;
            if normalized {
                v / u32::MAX as f64
            } else {
                v
            }
        }
        T::F32 => f32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f64,
    }
}
