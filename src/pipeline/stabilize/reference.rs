//! The initialisation frames registered to each other, and the paper model's background built
//! from them (its median image is then the stabiliser's fixed reference).
//!
//! The init frames of a shaking camera shake too, so the first frame alone is a poor
//! reference (it has the cars of that moment, and its own pose):
//!
//! 1. every init frame is registered to the first;
//! 2. the background's coordinates are centred on the mean pose of the reliable ones (so that
//!    the frames, shaking about it, leave as little of the background uncovered as possible);
//! 3. a grey median of the frames so aligned (estimation size) becomes the reference, and every
//!    init frame is registered again, to it (no cars, no single frame's blur or noise);
//! 4. the background model is built from the frames warped with these motions — from the
//!    reliable ones, when there are at least half as many as frames. Where a frame does not
//!    cover the background, it is filled from the frame nearest the mean pose (its own border
//!    replicated beyond it).

use super::estimate::{Estimate, Stabilizer};
use super::warp::{grey_of, grey_of_f32};
use super::Motion;
use crate::image::ColorImage;
use crate::params::Params;
use crate::pipeline::background::{self, BackgroundModel};
use crate::{Error, Result};
use opencv::core::{self, Mat, Scalar, Size, ToInputArray};
use opencv::imgproc;
use opencv::prelude::*;

/// What [`register_init`] gives.
pub struct Registered {
    /// The model built from the aligned frames.
    pub model: BackgroundModel,
    /// Every init frame warped into the background's coordinates (in order).
    pub aligned: Vec<ColorImage>,
    /// Their motions (background → frame) and fits.
    pub estimates: Vec<Estimate>,
}

/// `image` warped by `motion` into the background's coordinates, `size` pixels, the border
/// replicated (or taken from `fill` where given).
fn warp(image: &impl ToInputArray, motion: &Motion, size: Size, fill: Option<&Mat>) -> Result<Mat> {
    let mut dst = match fill {
        Some(f) => f.try_clone()?,
        None => Mat::default(),
    };
    let border = if fill.is_some() {
        core::BORDER_TRANSPARENT
    } else {
        core::BORDER_REPLICATE
    };
    imgproc::warp_affine(
        image,
        &mut dst,
        &motion.as_mat_f64()?,
        size,
        imgproc::INTER_LINEAR | imgproc::WARP_INVERSE_MAP,
        border,
        Scalar::all(0.0),
    )?;
    Ok(dst)
}

/// The mean of the motions' six entries (the mean pose, for small motions).
fn mean_motion(motions: &[Motion]) -> Motion {
    if motions.is_empty() {
        return Motion::IDENTITY;
    }
    let mut m = [0.0; 6];
    for x in motions {
        for (a, b) in m.iter_mut().zip(x.m) {
            *a += b;
        }
    }
    m.iter_mut().for_each(|v| *v /= motions.len() as f64);
    Motion { m }
}

/// Registers the init `frames` to each other (see the module documentation), builds the
/// model from them, and leaves the stabiliser's reference at the model's initial mean image.
pub fn register_init(
    stab: &mut Stabilizer,
    mut frames: Vec<ColorImage>,
    params: &Params,
) -> Result<Registered> {
    let Some(first) = frames.first() else {
        return Err(Error::Invalid(
            "no frames to build the background from".into(),
        ));
    };
    let (w, h) = (first.width, first.height);
    let size = Size::new(w as i32, h as i32);
    let (small, scale) = stab.small_size();
    // 1. Every frame against the first (grey, at the estimation size).
    let greys = frames
        .iter()
        .map(|f| stab.shrink(&grey_of(f)?))
        .collect::<Result<Vec<_>>>()?;
    stab.set_reference_small(greys[0].try_clone()?)?;
    let first_pass = greys
        .iter()
        .map(|g| stab.estimate_grey_small(g))
        .collect::<Result<Vec<_>>>()?;
    // 2. Centred on the mean pose: background → first frame's coordinates is `centre`⁻¹.
    let reliable: Vec<Motion> = first_pass
        .iter()
        .filter(|e| e.fit.reliable)
        .map(|e| e.motion)
        .collect();
    let centre = mean_motion(&reliable);
    let to_first = centre.inverse().unwrap_or_default();
    // 3. The grey median of the frames so aligned, the new reference; every frame again.
    let aligned_greys = greys
        .iter()
        .zip(&first_pass)
        .map(|(g, e)| {
            let m = warp(g, &e.motion.compose(&to_first).scaled(scale), small, None)?;
            Ok(m.data_bytes()?.to_vec())
        })
        .collect::<Result<Vec<_>>>()?;
    let planes: Vec<&[u8]> = aligned_greys.iter().map(|v| v.as_slice()).collect();
    let median = background::median_plane(&planes)?;
    let (sw, sh) = (small.width as usize, small.height as usize);
    stab.set_reference_small(grey_of_f32_plane(&median, sw, sh)?)?;
    let estimates = greys
        .iter()
        .map(|g| stab.estimate_grey_small(g))
        .collect::<Result<Vec<_>>>()?;
    drop(greys);
    // 4. The model from the aligned colour frames; the border from the frame nearest the
    //    mean pose.
    let nearest = estimates
        .iter()
        .enumerate()
        .filter(|(_, e)| e.fit.reliable)
        .min_by(|a, b| {
            let d = |e: &Estimate| e.motion.max_corner_distance(&Motion::IDENTITY, w, h);
            d(a.1).total_cmp(&d(b.1))
        })
        .map_or(0, |(i, _)| i);
    let fill = warp(
        &frames[nearest].as_mat()?,
        &estimates[nearest].motion,
        size,
        None,
    )?;
    for (f, e) in frames.iter_mut().zip(&estimates) {
        let warped = warp(&f.as_mat()?, &e.motion, size, Some(&fill))?;
        *f = ColorImage::from_mat(&warped)?;
    }
    let n_reliable = estimates.iter().filter(|e| e.fit.reliable).count();
    let model = if n_reliable * 2 >= frames.len() && n_reliable < frames.len() {
        let chosen: Vec<ColorImage> = frames
            .iter()
            .zip(&estimates)
            .filter(|(_, e)| e.fit.reliable)
            .map(|(f, _)| f.clone())
            .collect();
        BackgroundModel::from_frames(&chosen, params)?
    } else {
        BackgroundModel::from_frames(&frames, params)?
    };
    stab.set_reference(&grey_of_f32(&model.mean(), model.width, model.height)?)?;
    Ok(Registered {
        model,
        aligned: frames,
        estimates,
    })
}

/// An 8-bit grey `Mat` of a one-channel `f32` plane.
fn grey_of_f32_plane(plane: &[f32], width: usize, height: usize) -> Result<Mat> {
    if plane.len() != width * height {
        return Err(Error::Invalid("median plane size mismatch".into()));
    }
    let bytes: Vec<u8> = plane
        .iter()
        .map(|v| v.round().clamp(0.0, 255.0) as u8)
        .collect();
    let m = Mat::new_rows_cols_with_data(height as i32, width as i32, &bytes)?;
    Ok(m.try_clone()?)
}
