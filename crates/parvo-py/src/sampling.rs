//! Feeding the library's batch sampler from NumPy: the six coordinate
//! columns (u, v and the four derivatives, each of length N or 1) checked,
//! gathered into [`TexCoord2D`] batches, and the texels written straight
//! into the output array.

use crate::errors::value_err;
use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use parvo::glam::Vec4;
use parvo::{MipPyramid, Sampler, TexCoord2D};
use pyo3::PyResult;

/// The names of the six columns, in order.
const COLUMNS: [&str; 6] = ["u", "v", "dudx", "dvdx", "dudy", "dvdy"];

/// The sample count N (the longest column) and the columns as slices, each
/// checked to be contiguous and of length N or 1.
pub(crate) fn columns<'a>(
    arrays: [&'a PyReadonlyArray1<'_, f32>; 6],
) -> PyResult<(usize, Vec<&'a [f32]>)> {
    let n = arrays.iter().map(|a| a.len()).max().unwrap_or(0);
    let mut cols: Vec<&[f32]> = Vec::with_capacity(6);
    for (a, name) in arrays.into_iter().zip(COLUMNS) {
        let s = a
            .as_slice()
            .map_err(|_| value_err(format!("{name}: expected a contiguous array")))?;
        if let Some(k) = s.iter().position(|x| !x.is_finite()) {
            return Err(value_err(format!(
                "{name}[{k}] is {}: expected finite numbers",
                s[k]
            )));
        }
        if s.len() != n && s.len() != 1 {
            return Err(value_err(format!(
                "{name}: {} values, expected {n} or 1",
                s.len()
            )));
        }
        cols.push(s);
    }
    Ok((n, cols))
}

// The aligned path of `sample_into` reads four f32s as one Vec4.
const _: () = assert!(std::mem::size_of::<Vec4>() == 16);

/// [`sample_into`] in parallel, in chunks of `chunk` samples (each sample
/// is computed alone, so the result is the same for any chunking).
pub(crate) fn sample_par(
    pyramid: &MipPyramid,
    sampler: &Sampler,
    cols: &[&[f32]],
    out: &mut [f32],
    chunk: usize,
) {
    use rayon::prelude::*;
    out.par_chunks_mut(4 * chunk)
        .enumerate()
        .for_each(|(k, o)| sample_into(pyramid, sampler, cols, k * chunk, o));
}

/// Samples `n = out.len() / 4` coordinates, those from `first` of the
/// columns `cols` (each of length N or 1), in batches of the library's
/// batch API. The texels are
/// written straight into `out` when it is aligned for [`Vec4`] (NumPy's
/// allocations are), else through a buffer.
pub(crate) fn sample_into(
    pyramid: &MipPyramid,
    sampler: &Sampler,
    cols: &[&[f32]],
    first: usize,
    out: &mut [f32],
) {
    const BATCH: usize = 1024;
    let n = out.len() / 4;
    let mut coords = vec![TexCoord2D::default(); BATCH];
    let mut texels = Vec::new();
    let aligned = out.as_ptr().align_offset(std::mem::align_of::<Vec4>()) == 0;
    for start in (0..n).step_by(BATCH) {
        let len = BATCH.min(n - start);
        let c = &mut coords[..len];
        // One column at a time, so that the loops stay simple.
        let column = |k: usize| -> &[f32] {
            if cols[k].len() == 1 {
                &cols[k][..1]
            } else {
                &cols[k][first + start..first + start + len]
            }
        };
        if cols.iter().all(|col| col.len() != 1) {
            // All six are arrays: one pass, each coordinate written whole.
            let (u, v, a, b, d, e) = (
                column(0),
                column(1),
                column(2),
                column(3),
                column(4),
                column(5),
            );
            for (i, t) in c.iter_mut().enumerate() {
                *t = TexCoord2D {
                    u: u[i],
                    v: v[i],
                    dudx: a[i],
                    dvdx: b[i],
                    dudy: d[i],
                    dvdy: e[i],
                };
            }
        } else {
            macro_rules! fill {
                ($k:expr, $field:ident) => {
                    let col = column($k);
                    if col.len() == 1 {
                        c.iter_mut().for_each(|t| t.$field = col[0]);
                    } else {
                        c.iter_mut().zip(col).for_each(|(t, &x)| t.$field = x);
                    }
                };
            }
            fill!(0, u);
            fill!(1, v);
            fill!(2, dudx);
            fill!(3, dvdx);
            fill!(4, dudy);
            fill!(5, dvdy);
        }
        let o = &mut out[4 * start..4 * (start + len)];
        if aligned {
            // SAFETY: `o` holds 4 * len f32s, starts at an address aligned
            // for Vec4 (checked above; every chunk starts a multiple of 16
            // bytes after it), and glam's Vec4 is four f32s x, y, z, w
            // with no padding, so the memory is `len` valid Vec4s, borrowed
            // mutably and exclusively from `out` for this call.
            let v = unsafe { std::slice::from_raw_parts_mut(o.as_mut_ptr().cast::<Vec4>(), len) };
            sampler.sample_batch(pyramid, c, v);
        } else {
            texels.resize(len, Vec4::ZERO);
            sampler.sample_batch(pyramid, c, &mut texels[..len]);
            for (o, t) in o.chunks_exact_mut(4).zip(&texels) {
                o.copy_from_slice(&t.to_array());
            }
        }
    }
}
