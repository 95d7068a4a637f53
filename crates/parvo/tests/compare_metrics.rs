//! PSNR, SSIM, maximum error and heat maps on tiny images with hand-computed values.

use parvo::{
    error_heatmap, error_stats, heat_ramp, image_to_rgb8, max_abs_error, psnr_linear, psnr_srgb,
    ssim, ColorSpace, HeatmapOptions, Image, Mask, Rgb8View, SsimWindow, TexelData,
};

fn view(w: u32, h: u32, d: &[u8]) -> Rgb8View<'_> {
    Rgb8View::new(w, h, 3, d).unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn psnr_one_pixel_off_by_one_code_in_every_channel() {
    let a = [0, 0, 0, 100, 100, 100];
    let b = [0, 0, 0, 101, 101, 101];
    let s = error_stats(&view(2, 1, &a), &view(2, 1, &b), &Mask::All).unwrap();
    // MSE = 3 (1/255)^2 / 6 -> PSNR = 10 log10(2 * 255^2).
    assert!(close(s.mse_srgb, 0.5 / (255.0 * 255.0), 1e-18));
    assert!(
        close(s.psnr_srgb, 51.141_103_565_3, 1e-9),
        "{}",
        s.psnr_srgb
    );
    // Linear: d = srgb_to_linear(101/255) - srgb_to_linear(100/255)
    //           = 0.1301364767 - 0.1274376804; PSNR = 10 log10(2 / d^2).
    assert!(
        close(s.psnr_linear, 54.386_897_980_9, 1e-6),
        "{}",
        s.psnr_linear
    );
    assert_eq!(s.max_error, 1);
    assert_eq!((s.pixels, s.differing), (2, 1));
}

#[test]
fn psnr_one_channel_off_by_one_code() {
    let a = [0, 0, 0, 0, 0, 0];
    let b = [0, 0, 0, 0, 1, 0];
    let (va, vb) = (view(2, 1, &a), view(2, 1, &b));
    // MSE = (1/255)^2 / 6 -> 10 log10(6 * 255^2).
    let p = psnr_srgb(&va, &vb, &Mask::All).unwrap();
    assert!(close(p, 55.912_316_112_5, 1e-9), "{p}");
    // 1/255 is on the linear segment: 1/255/12.92 = 3.0352698e-4.
    let p = psnr_linear(&va, &vb, &Mask::All).unwrap();
    assert!(close(p, 78.137_566_385_7, 1e-6), "{p}");
    assert_eq!(max_abs_error(&va, &vb, &Mask::All).unwrap(), 1);
}

#[test]
fn psnr_worst_case_is_zero_db() {
    let a = [0u8; 12];
    let b = [255u8; 12];
    let s = error_stats(&view(2, 2, &a), &view(2, 2, &b), &Mask::All).unwrap();
    assert_eq!(s.psnr_srgb, 0.0);
    assert_eq!(s.psnr_linear, 0.0);
    assert_eq!(s.max_error, 255);
}

#[test]
fn identical_images_have_infinite_psnr() {
    let a = [7, 8, 9, 200, 100, 0];
    let s = error_stats(&view(2, 1, &a), &view(2, 1, &a), &Mask::All).unwrap();
    assert_eq!(s.psnr_srgb, f64::INFINITY);
    assert_eq!(s.psnr_linear, f64::INFINITY);
    assert_eq!(s.mse_srgb, 0.0);
    assert_eq!((s.max_error, s.differing), (0, 0));
}

#[test]
fn mask_limits_the_pixels() {
    // Row 0 identical, row 1 off by 2 codes in R.
    let a = [10, 10, 10, 10, 10, 10, 50, 0, 0, 50, 0, 0];
    let b = [10, 10, 10, 10, 10, 10, 52, 0, 0, 52, 0, 0];
    let (va, vb) = (view(2, 2, &a), view(2, 2, &b));
    let top = error_stats(&va, &vb, &Mask::Rows(0, 0)).unwrap();
    assert_eq!((top.psnr_srgb, top.pixels), (f64::INFINITY, 2));
    let bottom = error_stats(&va, &vb, &Mask::Rows(1, 1)).unwrap();
    // MSE = 2 * (2/255)^2 / 6.
    let expected = 10.0 * (3.0 * 255.0f64 * 255.0 / 4.0).log10();
    assert!(close(bottom.psnr_srgb, expected, 1e-9));
    let all = error_stats(&va, &vb, &Mask::All).unwrap();
    assert!(close(all.psnr_srgb, expected + 10.0 * 2.0f64.log10(), 1e-9));
    // A mask with no pixel is an error, not NaN.
    assert!(error_stats(&va, &vb, &Mask::Rows(5, 9)).is_err());
}

#[test]
fn different_sizes_are_an_error() {
    let a = [0u8; 6];
    let b = [0u8; 6];
    let e = error_stats(&view(2, 1, &a), &view(1, 2, &b), &Mask::All).unwrap_err();
    assert!(
        e.to_string().contains("2x1") && e.to_string().contains("1x2"),
        "{e}"
    );
    assert!(Rgb8View::new(2, 1, 3, &[0u8; 5]).is_err());
    assert!(Rgb8View::new(2, 1, 2, &[0u8; 4]).is_err());
}

/// Deterministic pseudo-random bytes.
fn noise(n: usize, seed: u32) -> Vec<u8> {
    let mut s = seed.wrapping_mul(2_654_435_761).wrapping_add(1);
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            (s >> 24) as u8
        })
        .collect()
}

/// SSIM computed directly from the definition: every window, every channel,
/// 2D weights, no separable passes.
fn ssim_direct(
    a: &[u8],
    b: &[u8],
    w: usize,
    h: usize,
    rows: (usize, usize),
    window: SsimWindow,
) -> f64 {
    let (n, w1): (usize, Vec<f64>) = match window {
        SsimWindow::Gaussian11 => {
            let g: Vec<f64> = (0..11)
                .map(|k| (-((k as f64 - 5.0).powi(2)) / 4.5).exp())
                .collect();
            let s: f64 = g.iter().sum();
            (11, g.iter().map(|v| v / s).collect())
        }
        SsimWindow::Box8 => (8, vec![0.125; 8]),
    };
    let (c1, c2) = (1e-4, 9e-4);
    let (mut total, mut count) = (0.0, 0);
    for k in 0..3 {
        for y0 in rows.0..=(rows.1 + 1 - n) {
            for x0 in 0..=(w - n) {
                let (mut ma, mut mb, mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0, 0.0, 0.0);
                for dy in 0..n {
                    for dx in 0..n {
                        let wt = w1[dx] * w1[dy];
                        let i = ((y0 + dy) * w + x0 + dx) * 3 + k;
                        let (p, q) = (a[i] as f64 / 255.0, b[i] as f64 / 255.0);
                        ma += wt * p;
                        mb += wt * q;
                        saa += wt * p * p;
                        sbb += wt * q * q;
                        sab += wt * p * q;
                    }
                }
                let (va, vb, cov) = (saa - ma * ma, sbb - mb * mb, sab - ma * mb);
                total += ((2.0 * ma * mb + c1) * (2.0 * cov + c2))
                    / ((ma * ma + mb * mb + c1) * (va + vb + c2));
                count += 1;
            }
        }
        let _ = h;
    }
    total / count as f64
}

#[test]
fn ssim_matches_the_direct_definition() {
    let (w, h) = (23, 19);
    let a = noise(w * h * 3, 1);
    // b = a plus structured and random changes, so SSIM is well inside (0, 1).
    let b: Vec<u8> = a
        .iter()
        .zip(noise(w * h * 3, 2))
        .map(|(&p, q)| (p / 2).saturating_add(q / 2).saturating_sub(10))
        .collect();
    let (va, vb) = (view(w as u32, h as u32, &a), view(w as u32, h as u32, &b));
    for window in [SsimWindow::Gaussian11, SsimWindow::Box8] {
        let got = ssim(&va, &vb, &Mask::All, window).unwrap();
        let want = ssim_direct(&a, &b, w, h, (0, h - 1), window);
        assert!(close(got, want, 1e-12), "{window:?}: {got} vs {want}");
        assert!(got > 0.05 && got < 0.99, "{got}");
        // Row masks keep only the windows entirely inside the rows.
        let got = ssim(&va, &vb, &Mask::Rows(3, 16), window).unwrap();
        let want = ssim_direct(&a, &b, w, h, (3, 16), window);
        assert!(close(got, want, 1e-12), "{window:?} rows: {got} vs {want}");
    }
}

#[test]
fn ssim_of_identical_images_is_one() {
    let a = noise(16 * 12 * 3, 3);
    let v = view(16, 12, &a);
    assert_eq!(
        ssim(&v, &v, &Mask::All, SsimWindow::Gaussian11).unwrap(),
        1.0
    );
    assert_eq!(ssim(&v, &v, &Mask::All, SsimWindow::Box8).unwrap(), 1.0);
}

#[test]
fn ssim_of_constant_images_is_the_luminance_term() {
    // a = 51/255 = 0.2, b = 102/255 = 0.4, no variance:
    // SSIM = (2 * 0.2 * 0.4 + C1) / (0.2^2 + 0.4^2 + C1) = 0.1601 / 0.2001.
    let a = vec![51u8; 12 * 12 * 3];
    let b = vec![102u8; 12 * 12 * 3];
    let s = ssim(
        &view(12, 12, &a),
        &view(12, 12, &b),
        &Mask::All,
        SsimWindow::Gaussian11,
    )
    .unwrap();
    assert!(close(s, 0.1601 / 0.2001, 1e-12), "{s}");
}

#[test]
fn ssim_needs_a_window_inside_the_mask() {
    let a = [0u8; 6];
    assert!(ssim(
        &view(2, 1, &a),
        &view(2, 1, &a),
        &Mask::All,
        SsimWindow::Box8
    )
    .is_err());
    let a = vec![0u8; 20 * 20 * 3];
    let v = view(20, 20, &a);
    // Seven rows cannot hold an 8x8 window.
    assert!(ssim(&v, &v, &Mask::Rows(0, 6), SsimWindow::Box8).is_err());
    assert!(ssim(&v, &v, &Mask::Rows(0, 7), SsimWindow::Box8).is_ok());
}

#[test]
fn heatmap_maps_errors_through_the_ramp() {
    let a = [0, 0, 0, 0, 0, 0, 9, 9, 9];
    let b = [0, 0, 0, 0, 0, 40, 9, 9, 9];
    let (va, vb) = (view(3, 1, &a), view(3, 1, &b));
    let (map, scale) = error_heatmap(&va, &vb, &Mask::All, &HeatmapOptions::default()).unwrap();
    assert_eq!(scale, 40.0);
    assert_eq!((map.width(), map.height(), map.channels()), (3, 1, 3));
    let TexelData::U8(d) = map.data() else {
        panic!("8-bit heat map expected")
    };
    let (zero, full) = (heat_ramp(0.0), heat_ramp(1.0));
    assert_eq!(&d[..], &[zero, full, zero].concat()[..]);
    // A fixed scale: 40 codes of 80 is the middle of the ramp.
    let options = HeatmapOptions {
        full_scale: Some(80.0),
        outside: [1, 2, 3],
    };
    let (map, _) = error_heatmap(&va, &vb, &Mask::All, &options).unwrap();
    let TexelData::U8(d) = map.data() else {
        panic!()
    };
    assert_eq!(&d[3..6], &heat_ramp(0.5));
    // Outside the mask: the given colour.
    let m = Mask::Rows(1, 1);
    let a2 = [0u8; 12];
    let (map, scale) = error_heatmap(&view(2, 2, &a2), &view(2, 2, &a2), &m, &options).unwrap();
    let TexelData::U8(d) = map.data() else {
        panic!()
    };
    assert_eq!(scale, 80.0);
    assert_eq!(&d[..6], &[1, 2, 3, 1, 2, 3]);
    assert_eq!(&d[6..9], &heat_ramp(0.0));
}

#[test]
fn images_convert_to_rgb8() {
    let grey = Image::new(2, 1, 1, ColorSpace::Srgb, TexelData::U8(vec![7, 200])).unwrap();
    assert_eq!(image_to_rgb8(&grey), vec![7, 7, 7, 200, 200, 200]);
    let rgba = Image::new(1, 1, 4, ColorSpace::Srgb, TexelData::U8(vec![1, 2, 3, 4])).unwrap();
    assert_eq!(image_to_rgb8(&rgba), vec![1, 2, 3]);
    let v = Rgb8View::from_image(&rgba).unwrap();
    assert_eq!((v.width(), v.height(), v.channels()), (1, 1, 4));
    let wide = Image::new(
        1,
        1,
        3,
        ColorSpace::Srgb,
        TexelData::U16(vec![0, 257, 65535]),
    )
    .unwrap();
    assert_eq!(image_to_rgb8(&wide), vec![0, 1, 255]);
    assert!(Rgb8View::from_image(&wide).is_err());
    let lin = Image::new(
        1,
        1,
        3,
        ColorSpace::Linear,
        TexelData::F32(vec![0.0, 0.5, 1.0]),
    )
    .unwrap();
    assert_eq!(image_to_rgb8(&lin), vec![0, 188, 255]);
    let enc = Image::new(
        1,
        1,
        3,
        ColorSpace::Srgb,
        TexelData::F32(vec![0.0, 0.5, 1.0]),
    )
    .unwrap();
    assert_eq!(image_to_rgb8(&enc), vec![0, 128, 255]);
}
