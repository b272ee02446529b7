//! The optics' mild blur: a small separable Gaussian, run row by row (a horizontal
//! pass per shaded row, a vertical pass over a ring of the last rows).

/// Largest blur kernel radius, px.
const MAX_BLUR_RADIUS: usize = 6;

/// A normalised, symmetric Gaussian kernel of radius ceil(2 sigma - 1/2) px (1 to 6:
/// the taps beyond it weigh under 2% of the centre); empty when sigma is 0 (blur
/// off).
pub(in crate::camera) fn gaussian_kernel(sigma_px: f64) -> Vec<f32> {
    if sigma_px <= 0.0 {
        return Vec::new();
    }
    let radius = ((2.0 * sigma_px - 0.5).ceil() as i64).clamp(1, MAX_BLUR_RADIUS as i64);
    let w: Vec<f64> = (-radius..=radius)
        .map(|x| (-(x * x) as f64 / (2.0 * sigma_px * sigma_px)).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|v| (v / sum) as f32).collect()
}

/// `dst[i] = w[0] centre[i] + sum_k w[k] (before[k][i] + after[k][i])`, in fixed
/// blocks the compiler vectorises with the accumulator in registers.
fn symmetric_taps(dst: &mut [f32], centre: &[f32], pairs: &[(&[f32], &[f32])], half: &[f32]) {
    const BLOCK: usize = 16;
    let w0 = half.first().copied().unwrap_or(1.0);
    let n = dst.len().min(centre.len());
    let full = n - n % BLOCK;
    for start in (0..full).step_by(BLOCK) {
        let block = start..start + BLOCK;
        let mut acc = [0.0f32; BLOCK];
        for (a, &v) in acc.iter_mut().zip(&centre[block.clone()]) {
            *a = w0 * v;
        }
        for ((before, after), &w) in pairs.iter().zip(&half[1..]) {
            let (b, f) = (&before[block.clone()], &after[block.clone()]);
            for ((a, &x), &y) in acc.iter_mut().zip(b).zip(f) {
                *a += w * (x + y);
            }
        }
        for (d, a) in dst[block].iter_mut().zip(acc) {
            *d = a;
        }
    }
    for i in full..n {
        let mut acc = w0 * centre[i];
        for ((before, after), &w) in pairs.iter().zip(&half[1..]) {
            acc += w * (before[i] + after[i]);
        }
        dst[i] = acc;
    }
}

/// Horizontal pass of the separable blur over one rgb row: `dst` = `src` * kernel,
/// edges clamped.
pub(in crate::camera) fn blur_row(src: &[f32], dst: &mut [f32], width: usize, kernel: &[f32]) {
    let radius = kernel.len() / 2;
    let row_len = 3 * width;
    let clamped = |x: usize, k: usize| (x + k).saturating_sub(radius).min(width - 1);
    let edge = |dst: &mut [f32], x: usize| {
        for c in 0..3 {
            let taps = kernel.iter().enumerate();
            let v = taps
                .map(|(k, w)| w * src.get(3 * clamped(x, k) + c).copied().unwrap_or(0.0))
                .sum();
            if let Some(d) = dst.get_mut(3 * x + c) {
                *d = v;
            }
        }
    };
    if width <= 2 * radius || src.len() < row_len || dst.len() < row_len {
        for x in 0..width {
            edge(dst, x);
        }
        return;
    }
    let (lo, hi) = (3 * radius, row_len - 3 * radius);
    let half = &kernel[radius..];
    let mut pairs: [(&[f32], &[f32]); MAX_BLUR_RADIUS] = [(&[], &[]); MAX_BLUR_RADIUS];
    for (k, pair) in pairs.iter_mut().enumerate().take(radius) {
        let o = 3 * (k + 1);
        *pair = (&src[lo - o..hi - o], &src[lo + o..hi + o]);
    }
    symmetric_taps(&mut dst[lo..hi], &src[lo..hi], &pairs[..radius], half);
    for x in (0..radius).chain(width - radius..width) {
        edge(dst, x);
    }
}

/// Vertical pass of the blur for output row `y`: `dst` = column-wise kernel over the
/// rows around y (edges clamped), image row r being held in slot r mod `slots` of
/// `src`.
pub(in crate::camera) fn blur_column_row(
    src: &[f32],
    dst: &mut [f32],
    y: usize,
    height: usize,
    slots: usize,
    kernel: &[f32],
) {
    let row_len = dst.len();
    let radius = kernel.len() / 2;
    let row = |r: usize| {
        let slot = r % slots.max(1);
        src.get(slot * row_len..(slot + 1) * row_len).unwrap_or(&[])
    };
    let centre = row(y);
    let mut pairs: [(&[f32], &[f32]); MAX_BLUR_RADIUS] = [(&[], &[]); MAX_BLUR_RADIUS];
    for (k, pair) in pairs.iter_mut().enumerate().take(radius) {
        *pair = (
            row(y.saturating_sub(k + 1)),
            row((y + k + 1).min(height - 1)),
        );
    }
    let pairs = &pairs[..radius.min(MAX_BLUR_RADIUS)];
    if centre.len() < row_len
        || pairs
            .iter()
            .any(|(a, b)| a.len() < row_len || b.len() < row_len)
    {
        dst.fill(0.0);
        return;
    }
    symmetric_taps(dst, centre, pairs, &kernel[radius..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_and_blur_preserve_flat_fields() {
        assert!(gaussian_kernel(0.0).is_empty());
        assert_eq!(gaussian_kernel(0.7).len(), 3);
        let k = gaussian_kernel(1.0);
        assert_eq!(k.len(), 5);
        assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!(k[2] > k[1] && k[1] > k[0] && (k[1] - k[3]).abs() < 1e-9);
        let (w, h) = (7, 3);
        let flat = vec![0.25f32; 3 * w * h];
        let mut tmp = vec![0.0; flat.len()];
        for (src, dst) in flat.chunks_exact(3 * w).zip(tmp.chunks_exact_mut(3 * w)) {
            blur_row(src, dst, w, &k);
        }
        assert!(tmp.iter().all(|v| (v - 0.25).abs() < 1e-6));
        let mut row = vec![0.0; 3 * w];
        blur_column_row(&tmp, &mut row, 0, h, h, &k);
        assert!(row.iter().all(|v| (v - 0.25).abs() < 1e-6));
        // An impulse spreads symmetrically and keeps its energy.
        let mut impulse = vec![0.0f32; 3 * 20];
        impulse[3 * 10 + 1] = 1.0;
        let mut out = vec![0.0; impulse.len()];
        blur_row(&impulse, &mut out, 20, &k);
        assert!((out[3 * 9 + 1] - out[3 * 11 + 1]).abs() < 1e-7);
        assert!((out.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(out[3 * 10], 0.0);
    }
}
