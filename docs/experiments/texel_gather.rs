//! Session 9 (issue 11, step 2) experiment, not part of the build: does a compact texel (u16 or 15-bit
//! linear RGBA, 8 bytes) make the bicubic gather cheaper than the f32 texel (16 bytes)?
//!
//! Standalone (std only, x86-64 with AVX2). To run it: `cargo run --release --example export_map -- \
//! /tmp/drop-undistort-cv2-remap` (or `benches/cv2_remap.py`, which does that), then copy this file to
//! `src/main.rs` of a fresh `cargo new gbench` (profile.release: opt-level 3, codegen-units 1) and
//! `cargo run --release`. It gathers the default view (1024² bicubic forward view of the bundled sample,
//! the export's f32 maps) one thread, min CPU time of 15 runs of each variant, alternately:
//!
//! - per pixel, scalar weights: f32 texels / u16 texels (4 × 128-bit loads a row) / u16 texels (one 256-bit
//!   load a row) / 15-bit texels with the horizontal pass in integers (`pmaddwd`, Q14 weights);
//! - batched (8 pixels' floors and weights across AVX2 lanes first, as apply's AVX2 rows do): f32 texels /
//!   15-bit integer rows;
//! - f32 bilinear per pixel, for scale.
//!
//! Measured 08:32–08:39 UTC 2026-12-17 on the 2-core AMD EPYC, load 8.4–17.7 (min of 15, CPU time):
//!
//!     bicubic f32 texels                   22.2–22.8 ms
//!     bicubic u16 texels                   24.4–24.7 ms   (max error 1.1e-5 linear, 0.032 sRGB code values)
//!     bicubic u16 texels, 256-bit rows     22.3–22.8 ms
//!     bilinear f32 texels                   7.8– 8.1 ms
//!     bicubic 15-bit texels, integer rows  27.5–27.6 ms   (6.3e-5 linear, 0.079 code values)
//!     batched bicubic f32 texels           10.2–13.9 ms   (bit-identical to the per-pixel f32 variant)
//!     batched bicubic 15-bit integer rows   9.6–10.1 ms
//!     cv2.remap, 1 thread, same maps:      bilinear RGB8 13.0 ms, INTER_CUBIC RGB8 33.4–34.4 ms,
//!                                          INTER_CUBIC f32 RGBA 25.9–26.5 ms (load 8.5–8.7)
//!
//! Conclusion: the gather is bound by arithmetic and per-pixel set-up, not by texel bytes (the view
//! magnifies the drop, so each texel is read by many output pixels, from cache): compact texels save 0–7 %
//! and cost a conversion pass (5–20 ms for the photo) and precision. What halves the cost is batching the
//! weights, which apply's AVX2 rows already do; the batched f32 gather alone (~10 ms, without apply's
//! gains, trust and clamping: a floor) is about 0.8× cv2 bilinear RGB8 on one thread, so map + resample
//! ≤ 1.5× bilinear needs the map at ≲ 10 ms for 1024² (it is ~25 ms idle today).
//!
//! Where the command's time goes (step 1; callgrind instruction counts, load-independent, of the
//! README-style command `drop-undistort examples/data/drop.png --center 383.6,207.5 --radius 160.2
//! --focal-px 3200 --view 0,0 --size 1024x1024 --no-check --threads 1`, commit f5294dd): 523 M in all;
//! the fused pass 299 M (57 %): building taps 175 M = 167 a pixel (`AngleProfile::locate_lanes` 87 M,
//! `ProfiledMap::lane_taps` 31 M, `ViewRays::pinhole_lanes` 17 M, `row_profiled` itself 30 M, the trust
//! 11 M), gathering 123 M = 118 a pixel; encoding 169 M (32 %: 102 M of it the per-pixel closure that
//! turns linear light into 8-bit sRGB, 97 a pixel, more than the gather; deflate and filters 63 M);
//! decoding 26 M (5 %; the photo's conversion to linear f32 6.5 M, 1.2 %); the drop's profile 28 M (5 %).
//! perf on the same command (load 8–10) agrees: gather 17–19 %, `locate_lanes_avx2` 13–14 %, the sRGB
//! closure 10–12 %. `benches/cv2_remap.py` at 08:39–08:47 (load 15, 2 threads): map 68.1 + resample
//! 45.3 ms against cv2 bilinear RGB8 24.4 ms (4.64×), resample / INTER_CUBIC RGB8 0.70, on linear f32
//! RGBA 1.02; one thread CPU: map 28.9 ms, apply 18.1 (f64 taps) / 12.7 ms (f32 taps) against cv2
//! bilinear RGB8 9.36 ms (5.01×), INTER_CUBIC f32 RGBA 17.87 ms (1.01× f64 taps, 0.71× f32 taps).
//!
//! Also tried in `resample/bicubic_avx2.rs` and dropped: two texel rows per 256-bit register in apply's
//! gather (bit-identical, 8 multiplies and 6 adds fewer per pixel, but 8 `vinsertf128` loads more):
//! `map_cpu apply` f64 taps 19.1 / 20.8 ms against 23.1 / 17.9 ms for the old binary, f32 taps 19.3 / 19.1
//! against 20.1 / 20.0 ms (load 11–12, alternately), no gain beyond the noise; callgrind 124.4 M against
//! 123.3 M instructions in `bicubic_row_avx2` for the README-style command.

// Standalone gather microbench: the default view's map (export_map) over the sample photo, one thread.
use std::arch::x86_64::*;
use std::time::Instant;

fn read_f32(p: &str) -> Vec<f32> {
    std::fs::read(p).unwrap().chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect()
}
fn cpu() -> f64 {
    #[repr(C)]
    struct Ts {
        s: i64,
        n: i64,
    }
    extern "C" {
        fn clock_gettime(c: i32, t: *mut Ts) -> i32;
    }
    let mut t = Ts { s: 0, n: 0 };
    unsafe { clock_gettime(3, &mut t) };
    t.s as f64 + t.n as f64 * 1e-9
}
#[inline(always)]
fn cr(t: f32) -> [f32; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [-0.5 * t3 + t2 - 0.5 * t, 1.5 * t3 - 2.5 * t2 + 1.0, -1.5 * t3 + 2.0 * t2 + 0.5 * t, 0.5 * t3 - 0.5 * t2]
}
struct Img<T> {
    w: usize,
    h: usize,
    px: Vec<T>,
}

#[target_feature(enable = "avx2")]
unsafe fn g_f32(img: &Img<[f32; 4]>, mx: &[f32], my: &[f32], out: &mut [[f32; 4]]) {
    for k in 0..mx.len() {
        let (x, y) = (mx[k], my[k]);
        if !(x >= 1.0 && y >= 1.0 && x < img.w as f32 - 2.0 && y < img.h as f32 - 2.0) {
            out[k] = [0.0; 4];
            continue;
        }
        let (ix, iy) = (x as i32, y as i32);
        let (wx, wy) = (cr(x - ix as f32), cr(y - iy as f32));
        let base = img.px.as_ptr().add((iy as usize - 1) * img.w + ix as usize - 1).cast::<f32>();
        let mut acc = _mm_setzero_ps();
        for j in 0..4 {
            let r = base.add(4 * j * img.w);
            let mut s = _mm_mul_ps(_mm_loadu_ps(r), _mm_set1_ps(wx[0]));
            for i in 1..4 {
                s = _mm_add_ps(s, _mm_mul_ps(_mm_loadu_ps(r.add(4 * i)), _mm_set1_ps(wx[i])));
            }
            acc = _mm_add_ps(acc, _mm_mul_ps(s, _mm_set1_ps(wy[j])));
        }
        _mm_storeu_ps(out[k].as_mut_ptr(), acc);
    }
}
#[target_feature(enable = "avx2")]
unsafe fn g_u16(img: &Img<[u16; 4]>, mx: &[f32], my: &[f32], out: &mut [[f32; 4]]) {
    let scale = _mm_set1_ps(1.0 / 65535.0);
    for k in 0..mx.len() {
        let (x, y) = (mx[k], my[k]);
        if !(x >= 1.0 && y >= 1.0 && x < img.w as f32 - 2.0 && y < img.h as f32 - 2.0) {
            out[k] = [0.0; 4];
            continue;
        }
        let (ix, iy) = (x as i32, y as i32);
        let (wx, wy) = (cr(x - ix as f32), cr(y - iy as f32));
        let base = img.px.as_ptr().add((iy as usize - 1) * img.w + ix as usize - 1).cast::<u8>();
        let mut acc = _mm_setzero_ps();
        for j in 0..4 {
            let r = base.add(8 * j * img.w);
            let t = |i: usize| _mm_cvtepi32_ps(_mm_cvtepu16_epi32(_mm_loadl_epi64(r.add(8 * i).cast())));
            let mut s = _mm_mul_ps(t(0), _mm_set1_ps(wx[0]));
            for i in 1..4 {
                s = _mm_add_ps(s, _mm_mul_ps(t(i), _mm_set1_ps(wx[i])));
            }
            acc = _mm_add_ps(acc, _mm_mul_ps(s, _mm_set1_ps(wy[j])));
        }
        _mm_storeu_ps(out[k].as_mut_ptr(), _mm_mul_ps(acc, scale));
    }
}
// u16 texels, a row's 4 texels (32 bytes) in one load, two texels per 256-bit register.
#[target_feature(enable = "avx2")]
unsafe fn g_u16w(img: &Img<[u16; 4]>, mx: &[f32], my: &[f32], out: &mut [[f32; 4]]) {
    let scale = _mm_set1_ps(1.0 / 65535.0);
    for k in 0..mx.len() {
        let (x, y) = (mx[k], my[k]);
        if !(x >= 1.0 && y >= 1.0 && x < img.w as f32 - 2.0 && y < img.h as f32 - 2.0) {
            out[k] = [0.0; 4];
            continue;
        }
        let (ix, iy) = (x as i32, y as i32);
        let (wx, wy) = (cr(x - ix as f32), cr(y - iy as f32));
        let w01 = _mm256_setr_ps(wx[0], wx[0], wx[0], wx[0], wx[1], wx[1], wx[1], wx[1]);
        let w23 = _mm256_setr_ps(wx[2], wx[2], wx[2], wx[2], wx[3], wx[3], wx[3], wx[3]);
        let base = img.px.as_ptr().add((iy as usize - 1) * img.w + ix as usize - 1).cast::<u8>();
        let mut acc = _mm256_setzero_ps();
        for j in 0..4 {
            let row = _mm256_loadu_si256(base.add(8 * j * img.w).cast());
            let lo = _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(_mm256_castsi256_si128(row)));
            let hi = _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(_mm256_extracti128_si256::<1>(row)));
            let s = _mm256_add_ps(_mm256_mul_ps(lo, w01), _mm256_mul_ps(hi, w23));
            acc = _mm256_add_ps(acc, _mm256_mul_ps(s, _mm256_set1_ps(wy[j])));
        }
        let v = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps::<1>(acc));
        _mm_storeu_ps(out[k].as_mut_ptr(), _mm_mul_ps(v, scale));
    }
}
// f32 texels, bilinear (what cv2's INTER_LINEAR does, for our texel format).
#[target_feature(enable = "avx2")]
unsafe fn l_f32(img: &Img<[f32; 4]>, mx: &[f32], my: &[f32], out: &mut [[f32; 4]]) {
    for k in 0..mx.len() {
        let (x, y) = (mx[k], my[k]);
        if !(x >= 0.0 && y >= 0.0 && x < img.w as f32 - 1.0 && y < img.h as f32 - 1.0) {
            out[k] = [0.0; 4];
            continue;
        }
        let (ix, iy) = (x as i32, y as i32);
        let (fx, fy) = (x - ix as f32, y - iy as f32);
        let b = img.px.as_ptr().add(iy as usize * img.w + ix as usize).cast::<f32>();
        let r0 = _mm_add_ps(
            _mm_mul_ps(_mm_loadu_ps(b), _mm_set1_ps(1.0 - fx)),
            _mm_mul_ps(_mm_loadu_ps(b.add(4)), _mm_set1_ps(fx)),
        );
        let b1 = b.add(4 * img.w);
        let r1 = _mm_add_ps(
            _mm_mul_ps(_mm_loadu_ps(b1), _mm_set1_ps(1.0 - fx)),
            _mm_mul_ps(_mm_loadu_ps(b1.add(4)), _mm_set1_ps(fx)),
        );
        _mm_storeu_ps(
            out[k].as_mut_ptr(),
            _mm_add_ps(_mm_mul_ps(r0, _mm_set1_ps(1.0 - fy)), _mm_mul_ps(r1, _mm_set1_ps(fy))),
        );
    }
}
// 15-bit linear texels (i16), the horizontal pass in integers (pmaddwd, Q14 weights), the vertical in f32.
#[target_feature(enable = "avx2")]
unsafe fn g_i15(img: &Img<[i16; 4]>, mx: &[f32], my: &[f32], out: &mut [[f32; 4]]) {
    let scale = _mm_set1_ps(1.0 / (16384.0 * 32767.0));
    let shuf = _mm256_setr_epi8(
        0, 1, 8, 9, 2, 3, 10, 11, 4, 5, 12, 13, 6, 7, 14, 15, 0, 1, 8, 9, 2, 3, 10, 11, 4, 5, 12, 13, 6, 7, 14, 15,
    );
    for k in 0..mx.len() {
        let (x, y) = (mx[k], my[k]);
        if !(x >= 1.0 && y >= 1.0 && x < img.w as f32 - 2.0 && y < img.h as f32 - 2.0) {
            out[k] = [0.0; 4];
            continue;
        }
        let (ix, iy) = (x as i32, y as i32);
        let (wx, wy) = (cr(x - ix as f32), cr(y - iy as f32));
        let q = |w: f32| (w * 16384.0).round() as i32;
        let (q0, q2, q3) = (q(wx[0]), q(wx[2]), q(wx[3]));
        let q1 = 16384 - q0 - q2 - q3;
        let p01 = (q0 & 0xffff) | (q1 << 16);
        let p23 = (q2 & 0xffff) | (q3 << 16);
        let wq = _mm256_setr_epi32(p01, p01, p01, p01, p23, p23, p23, p23);
        let base = img.px.as_ptr().add((iy as usize - 1) * img.w + ix as usize - 1).cast::<u8>();
        let mut acc = _mm256_setzero_ps();
        for j in 0..4 {
            let row = _mm256_shuffle_epi8(_mm256_loadu_si256(base.add(8 * j * img.w).cast()), shuf);
            let s = _mm256_cvtepi32_ps(_mm256_madd_epi16(row, wq));
            acc = _mm256_add_ps(acc, _mm256_mul_ps(s, _mm256_set1_ps(wy[j])));
        }
        let v = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps::<1>(acc));
        _mm_storeu_ps(out[k].as_mut_ptr(), _mm_mul_ps(v, scale));
    }
}
// Batched: 8 pixels' floors and weights across AVX2 lanes first (as apply's AVX2 rows do), then the gathers.
#[target_feature(enable = "avx2")]
unsafe fn weights8(img_w: usize, img_h: usize, mx: &[f32], my: &[f32], first: &mut [usize; 8], w: &mut [[f32; 8]; 8]) {
    let (x, y) = (_mm256_loadu_ps(mx.as_ptr()), _mm256_loadu_ps(my.as_ptr()));
    let one = _mm256_set1_ps(1.0);
    let inside = _mm256_and_ps(
        _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(x, one), _mm256_cmp_ps::<_CMP_GE_OQ>(y, one)),
        _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_LT_OQ>(x, _mm256_set1_ps(img_w as f32 - 2.0)),
            _mm256_cmp_ps::<_CMP_LT_OQ>(y, _mm256_set1_ps(img_h as f32 - 2.0)),
        ),
    );
    let x = _mm256_blendv_ps(one, x, inside);
    let y = _mm256_blendv_ps(one, y, inside);
    let (ix, iy) = (_mm256_cvttps_epi32(x), _mm256_cvttps_epi32(y));
    let (fx, fy) = (_mm256_sub_ps(x, _mm256_cvtepi32_ps(ix)), _mm256_sub_ps(y, _mm256_cvtepi32_ps(iy)));
    let h = _mm256_set1_ps(0.5);
    let cr8 = |t: __m256| {
        let (t2, t3) = (_mm256_mul_ps(t, t), _mm256_mul_ps(_mm256_mul_ps(t, t), t));
        [
            _mm256_sub_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(-0.5), t3), t2), _mm256_mul_ps(h, t)),
            _mm256_add_ps(
                _mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(1.5), t3), _mm256_mul_ps(_mm256_set1_ps(2.5), t2)),
                one,
            ),
            _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(-1.5), t3), _mm256_mul_ps(_mm256_set1_ps(2.0), t2)),
                _mm256_mul_ps(h, t),
            ),
            _mm256_sub_ps(_mm256_mul_ps(h, t3), _mm256_mul_ps(h, t2)),
        ]
    };
    let (a, b) = (cr8(fx), cr8(fy));
    for i in 0..4 {
        _mm256_storeu_ps(w[i].as_mut_ptr(), a[i]);
        _mm256_storeu_ps(w[4 + i].as_mut_ptr(), b[i]);
    }
    let mut ixa = [0i32; 8];
    let mut iya = [0i32; 8];
    let mut ins = [0i32; 8];
    _mm256_storeu_si256(ixa.as_mut_ptr().cast(), ix);
    _mm256_storeu_si256(iya.as_mut_ptr().cast(), iy);
    _mm256_storeu_si256(ins.as_mut_ptr().cast(), _mm256_castps_si256(inside));
    for k in 0..8 {
        first[k] = if ins[k] != 0 { (iya[k] as usize - 1) * img_w + ixa[k] as usize - 1 } else { usize::MAX };
    }
}
#[target_feature(enable = "avx2")]
unsafe fn gb_f32(img: &Img<[f32; 4]>, mx: &[f32], my: &[f32], out: &mut [[f32; 4]]) {
    let (mut first, mut w) = ([0usize; 8], [[0f32; 8]; 8]);
    for c in 0..mx.len() / 8 {
        weights8(img.w, img.h, &mx[8 * c..], &my[8 * c..], &mut first, &mut w);
        for k in 0..8 {
            if first[k] == usize::MAX {
                out[8 * c + k] = [0.0; 4];
                continue;
            }
            let base = img.px.as_ptr().add(first[k]).cast::<f32>();
            let mut acc = _mm_setzero_ps();
            for j in 0..4 {
                let r = base.add(4 * j * img.w);
                let mut s = _mm_mul_ps(_mm_loadu_ps(r), _mm_set1_ps(w[0][k]));
                for i in 1..4 {
                    s = _mm_add_ps(s, _mm_mul_ps(_mm_loadu_ps(r.add(4 * i)), _mm_set1_ps(w[i][k])));
                }
                acc = _mm_add_ps(acc, _mm_mul_ps(s, _mm_set1_ps(w[4 + j][k])));
            }
            _mm_storeu_ps(out[8 * c + k].as_mut_ptr(), acc);
        }
    }
}
#[target_feature(enable = "avx2")]
unsafe fn gb_i15(img: &Img<[i16; 4]>, mx: &[f32], my: &[f32], out: &mut [[f32; 4]]) {
    let scale = _mm_set1_ps(1.0 / (16384.0 * 32767.0));
    let shuf = _mm256_setr_epi8(
        0, 1, 8, 9, 2, 3, 10, 11, 4, 5, 12, 13, 6, 7, 14, 15, 0, 1, 8, 9, 2, 3, 10, 11, 4, 5, 12, 13, 6, 7, 14, 15,
    );
    let (mut first, mut w) = ([0usize; 8], [[0f32; 8]; 8]);
    let (mut p01, mut p23) = ([0i32; 8], [0i32; 8]);
    for c in 0..mx.len() / 8 {
        weights8(img.w, img.h, &mx[8 * c..], &my[8 * c..], &mut first, &mut w);
        let q = |i: usize| _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(w[i].as_ptr()), _mm256_set1_ps(16384.0)));
        let (q0, q2, q3) = (q(0), q(2), q(3));
        let q1 = _mm256_sub_epi32(_mm256_sub_epi32(_mm256_sub_epi32(_mm256_set1_epi32(16384), q0), q2), q3);
        let m = _mm256_set1_epi32(0xffff);
        _mm256_storeu_si256(
            p01.as_mut_ptr().cast(),
            _mm256_or_si256(_mm256_and_si256(q0, m), _mm256_slli_epi32::<16>(q1)),
        );
        _mm256_storeu_si256(
            p23.as_mut_ptr().cast(),
            _mm256_or_si256(_mm256_and_si256(q2, m), _mm256_slli_epi32::<16>(q3)),
        );
        for k in 0..8 {
            if first[k] == usize::MAX {
                out[8 * c + k] = [0.0; 4];
                continue;
            }
            let wq =
                _mm256_inserti128_si256::<1>(_mm256_castsi128_si256(_mm_set1_epi32(p01[k])), _mm_set1_epi32(p23[k]));
            let base = img.px.as_ptr().add(first[k]).cast::<u8>();
            let mut acc = _mm256_setzero_ps();
            for j in 0..4 {
                let row = _mm256_shuffle_epi8(_mm256_loadu_si256(base.add(8 * j * img.w).cast()), shuf);
                let s = _mm256_cvtepi32_ps(_mm256_madd_epi16(row, wq));
                acc = _mm256_add_ps(acc, _mm256_mul_ps(s, _mm256_set1_ps(w[4 + j][k])));
            }
            let v = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps::<1>(acc));
            _mm_storeu_ps(out[8 * c + k].as_mut_ptr(), _mm_mul_ps(v, scale));
        }
    }
}
fn srgb(v: f32) -> f64 {
    let v = (v as f64).clamp(0.0, 1.0);
    255.0 * if v <= 0.0031308 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 }
}
fn main() {
    let d = "/tmp/drop-undistort-cv2-remap";
    let s: Vec<usize> = std::fs::read_to_string(format!("{d}/sizes.txt"))
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let (pw, ph, w, h) = (s[0], s[1], s[2], s[3]);
    let (mx, my) = (read_f32(&format!("{d}/map_x.f32")), read_f32(&format!("{d}/map_y.f32")));
    let raw = read_f32(&format!("{d}/photo_rgba.f32"));
    let f = Img { w: pw, h: ph, px: raw.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect::<Vec<_>>() };
    let t = Instant::now();
    let q = Img {
        w: pw,
        h: ph,
        px: f.px.iter().map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16)).collect::<Vec<_>>(),
    };
    let conv = t.elapsed().as_secs_f64() * 1e3;
    let r = Img {
        w: pw,
        h: ph,
        px: f.px.iter().map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 32767.0).round() as i16)).collect::<Vec<_>>(),
    };
    let mut outs = vec![vec![[0f32; 4]; w * h]; 7];
    let runs: [(&str, &dyn Fn(&mut [[f32; 4]])); 7] = [
        ("bicubic f32 texels", &|o| unsafe { g_f32(&f, &mx, &my, o) }),
        ("bicubic u16 texels", &|o| unsafe { g_u16(&q, &mx, &my, o) }),
        ("bicubic u16 texels, 256-bit rows", &|o| unsafe { g_u16w(&q, &mx, &my, o) }),
        ("bilinear f32 texels", &|o| unsafe { l_f32(&f, &mx, &my, o) }),
        ("bicubic 15-bit texels, integer rows", &|o| unsafe { g_i15(&r, &mx, &my, o) }),
        ("batched bicubic f32 texels", &|o| unsafe { gb_f32(&f, &mx, &my, o) }),
        ("batched bicubic 15-bit integer rows", &|o| unsafe { gb_i15(&r, &mx, &my, o) }),
    ];
    let mut best = [f64::INFINITY; 7];
    for _ in 0..15 {
        for (i, (_, run)) in runs.iter().enumerate() {
            let t = cpu();
            run(&mut outs[i]);
            best[i] = best[i].min(cpu() - t);
        }
    }
    let mut fresh = f64::INFINITY;
    for _ in 0..15 {
        let t = cpu();
        let mut o: Vec<[f32; 4]> = Vec::with_capacity(w * h);
        unsafe { o.set_len(w * h) };
        unsafe { gb_f32(&f, &mx, &my, &mut o) };
        fresh = fresh.min(cpu() - t);
        std::hint::black_box(&o);
    }
    println!("  batched bicubic f32, fresh output each run: {:.2} ms", fresh * 1e3);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap();
    println!(
        "{w}x{h} from {pw}x{ph}, one thread, min CPU of 15 (load {}); f32 -> u16 conversion {conv:.2} ms",
        load.split_whitespace().next().unwrap()
    );
    for (i, (name, _)) in runs.iter().enumerate() {
        println!("  {name:34} {:7.2} ms", best[i] * 1e3);
    }
    for i in [1, 2, 4, 5, 6] {
        let (mut lin, mut code, mut rgb_lin) = (0f64, 0f64, 0f64);
        for (a, b) in outs[0].iter().zip(&outs[i]) {
            for c in 0..3 {
                rgb_lin = rgb_lin.max((a[c] as f64 - b[c] as f64).abs());
                code = code.max((srgb(a[c]) - srgb(b[c])).abs());
            }
            lin = lin.max((a[3] as f64 - b[3] as f64).abs());
        }
        println!(
            "  {}: max |diff| vs f32 texels: rgb {rgb_lin:.2e} linear, {code:.4} sRGB code values; alpha {lin:.2e}",
            runs[i].0
        );
    }
}
