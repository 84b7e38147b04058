//! Label mode: every labelling command applied to the clip's labels.

use super::*;
use crate::app::clip::Clip;
use std::time::Instant;
use trafficscope::ground_truth::store::LabelFile;
use trafficscope::ground_truth::{self, FrameRange};
use trafficscope::labelling::{self};

/// What an edit says it did (shown in the panel), or why it was not done.
pub type Outcome = Result<Option<String>, String>;

/// Boxes: draw, move, select, class, delete, copy, propagate, interpolate.
pub fn edit_boxes(clip: &mut Clip, st: &mut LabelState, frame: usize, cmd: LabelCmd) -> Outcome {
    use LabelCmd as C;
    let sel = st.selected;
    let err = |e: trafficscope::Error| e.to_string();
    match cmd {
        C::Draw { frame, bbox } => {
            settle_new_label(clip, st);
            let label = st.new_label;
            let l = ensure_labels(clip);
            let id = l.editor.add_object(label, frame, bbox).map_err(err)?;
            st.selected = Some(id);
            Ok(Some(format!("object {id} ({})", label.name())))
        }
        C::SetBox {
            id,
            frame,
            bbox,
            coalesce,
        } => {
            let l = ensure_labels(clip);
            l.editor.set_box(id, frame, bbox, coalesce).map_err(err)?;
            st.selected = Some(id);
            Ok(None)
        }
        C::Pick(id) => objects::pick(clip, st, id, frame),
        C::Jump(to) => objects::jump(clip, st, frame, to),
        C::Select(id) => {
            st.selected = id;
            Ok(None)
        }
        C::SetLabel(label) => match sel {
            Some(id) => {
                ensure_labels(clip)
                    .editor
                    .set_label(id, label)
                    .map_err(err)?;
                Ok(Some(format!("object {id} is now {}", label.name())))
            }
            None => {
                st.new_label = label;
                st.class_chosen = true;
                Ok(Some(format!("new boxes are {}", label.name())))
            }
        },
        C::DeleteBox => {
            let id = sel.ok_or("select a box first")?;
            let l = ensure_labels(clip);
            l.editor.delete_box(id, frame).map_err(err)?;
            if l.editor.object(id).is_none() {
                st.selected = None;
            }
            Ok(Some(format!("deleted the box of {id} in frame {frame}")))
        }
        C::DeleteObject => {
            let id = sel.ok_or("select an object first")?;
            ensure_labels(clip).editor.delete_object(id).map_err(err)?;
            st.selected = None;
            Ok(Some(format!("deleted object {id}")))
        }
        C::CopyToNext { all } => {
            let ids: Vec<u32> = if all {
                Vec::new()
            } else {
                sel.into_iter().collect()
            };
            let n = ensure_labels(clip)
                .editor
                .copy_boxes(&ids, frame, 1)
                .map_err(err)?;
            clip.time
                .apply(trafficscope::viewer::playback::TimeCommand::Step(1));
            Ok(Some(format!("copied {n} box(es) to frame {}", frame + 1)))
        }
        C::Propagate(n) => objects::follow(clip, sel, frame, n),
        C::Interpolate { all } => {
            let ids: Vec<u32> = if all {
                Vec::new()
            } else {
                vec![sel.ok_or("select an object first (Shift+I: all objects)")?]
            };
            let k = ensure_labels(clip).editor.interpolate(&ids).map_err(err)?;
            Ok(Some(format!("interpolated {k} box(es)")))
        }
        C::Straighten => {
            let id = sel.ok_or("select an object first")?;
            let k = ensure_labels(clip).editor.straighten(id).map_err(err)?;
            Ok(Some(format!("straightened: {k} interpolated box(es)")))
        }
        C::StraightenDrafts => {
            let n = ensure_labels(clip).editor.straighten_drafts();
            Ok(Some(format!("straightened {n} draft(s)")))
        }
        _ => Ok(None),
    }
}

/// Objects: promote drafts, split, join, change id, accept, undo and redo.
pub fn edit_objects(
    clip: &mut Clip,
    st: &mut LabelState,
    frame: usize,
    eval_window: Option<(usize, usize)>,
    cmd: LabelCmd,
) -> Outcome {
    use LabelCmd as C;
    let sel = st.selected;
    let err = |e: trafficscope::Error| e.to_string();
    match cmd {
        C::PromoteTracks { frames } => {
            let window = match frames {
                Promote::Here => None,
                Promote::Window => Some(st.draft_window.or(eval_window).unwrap_or((frame, frame))),
                Promote::Ahead => Some(st.ahead(frame, clip.info.frame_count)),
            };
            promote_tracks(clip, st, frame, window)
        }
        C::PromoteDetections => {
            let cands = labelling::detection_candidates(&clip.store, frame, &clip.params);
            if cands.is_empty() {
                return Err(format!(
                    "the pipeline has no detection in frame {frame} (yet)"
                ));
            }
            let ids = ensure_labels(clip).editor.promote(&cands).map_err(err)?;
            Ok(Some(format!(
                "promoted {} detection(s) as drafts",
                ids.len()
            )))
        }
        C::Split => {
            let id = sel.ok_or("select an object first")?;
            let n = ensure_labels(clip).editor.split(id, frame).map_err(err)?;
            st.selected = Some(n);
            Ok(Some(format!(
                "object {id} split: from frame {frame} on it is {n}"
            )))
        }
        C::Join(other) => {
            let id = sel.ok_or("select the object to keep first")?;
            ensure_labels(clip).editor.join(id, other).map_err(err)?;
            Ok(Some(format!("object {other} joined into {id}")))
        }
        C::SetId(new_id) => {
            let id = sel.ok_or("select an object first")?;
            ensure_labels(clip).editor.set_id(id, new_id).map_err(err)?;
            st.selected = Some(new_id);
            Ok(Some(format!("object {id} is now {new_id}")))
        }
        C::Accept { all } => {
            let l = ensure_labels(clip);
            let ids: Vec<u32> = if all {
                l.editor
                    .objects()
                    .filter(|o| o.draft)
                    .map(|o| o.id)
                    .collect()
            } else {
                vec![sel.ok_or("select an object first (Shift+Enter: all drafts)")?]
            };
            l.editor.accept(&ids).map_err(err)?;
            Ok(Some(format!("accepted {} object(s)", ids.len())))
        }
        C::Undo => {
            let l = clip.labels.as_mut().ok_or("nothing to undo")?;
            let name = l.editor.undo().ok_or("nothing to undo")?;
            Ok(Some(format!("undid: {name}")))
        }
        C::Redo => {
            let l = clip.labels.as_mut().ok_or("nothing to redo")?;
            let name = l.editor.redo().ok_or("nothing to redo")?;
            Ok(Some(format!("redid: {name}")))
        }
        _ => Ok(None),
    }
}

/// Label files: import, export, save as.
pub fn label_files(clip: &mut Clip, cmd: LabelCmd) -> Outcome {
    use LabelCmd as C;
    let err = |e: trafficscope::Error| e.to_string();
    match cmd {
        C::Import(p) => {
            let gt = ground_truth::read_ground_truth(&p, &ground_truth::ReadOptions::default())
                .map_err(err)?;
            let here = clip_info(clip);
            gt.check_fits(&here)
                .map_err(|e| format!("{} is for another clip: {e}", p.display()))?;
            let l = ensure_labels(clip);
            l.editor.replace_objects(&gt);
            Ok(Some(format!(
                "imported {} object(s) from {} (Ctrl+Z undoes)",
                gt.objects.len(),
                p.display()
            )))
        }
        C::Export(p, format) => {
            let gt = match &clip.labels {
                Some(l) => l.editor.ground_truth(),
                None => clip
                    .ground_truth
                    .clone()
                    .ok_or("there are no labels to export")?,
            };
            ground_truth::write_ground_truth(&p, &gt, format).map_err(err)?;
            Ok(Some(format!(
                "exported {} object(s) to {}",
                gt.objects.len(),
                p.display()
            )))
        }
        C::SaveAs(p) => {
            let l = ensure_labels(clip);
            let mut file = LabelFile::new(&p);
            file.save_overwriting(&l.editor.ground_truth())
                .map_err(err)?;
            l.file = file;
            l.saved_revision = l.editor.revision();
            l.dirty = None;
            l.last_saved = Some(Instant::now());
            clip.ground_truth_path = Some(p.clone());
            Ok(Some(format!("labels are now saved to {}", p.display())))
        }
        _ => Ok(None),
    }
}

/// The pipeline's tracks as drafts: in this frame (R, `window` none), or in the frames `window`
/// (Shift+R: the label panel's window, by default the evaluation window as chosen, labelled
/// frames or not; Ctrl+R: the next frames from this one). A track promoted before extends its
/// draft instead of making a new object; R with a draft selected extends that draft with its
/// track's box here.
fn promote_tracks(
    clip: &mut Clip,
    st: &mut LabelState,
    frame: usize,
    window: Option<(usize, usize)>,
) -> Outcome {
    let err = |e: trafficscope::Error| e.to_string();
    let (a, b) = window.unwrap_or((frame, frame));
    let window = window.is_some();
    let w = FrameRange::new(a.min(b), b.max(a)).map_err(err)?;
    let frames = format!("{}–{}", w.first, w.last);
    // Shaped like a labeller's boxes: each track smoothed over all the frames analysed.
    let smooth = trafficscope::analysis::smooth::SmoothParams::default();
    let mut cands = labelling::smoothed_track_candidates(&clip.store, w, &smooth);
    if cands.is_empty() {
        return Err(format!(
            "the pipeline has no tracked object in frames {frames} (yet)"
        ));
    }
    let l = ensure_labels(clip);
    // Drafts promoted before, by the track they came from.
    let mut into: std::collections::BTreeMap<u32, u32> = st
        .draft_sources
        .iter()
        .filter(|(_, id)| l.editor.object(**id).is_some_and(|o| o.draft))
        .map(|(s, id)| (*s, *id))
        .collect();
    let selected = st
        .selected
        .and_then(|id| l.editor.object(id))
        .filter(|o| o.draft);
    if let (false, Some(o)) = (window, selected) {
        let src = into
            .iter()
            .find(|(_, id)| **id == o.id)
            .map(|(s, _)| *s)
            .or_else(|| closest_track(o, frame, &cands))
            .ok_or_else(|| {
                format!(
                    "no track of the pipeline in frame {frame} is object {}'s",
                    o.id
                )
            })?;
        let id = o.id;
        cands.retain(|c| c.source_id == src);
        if cands.is_empty() {
            return Err(format!(
                "track {src} (object {id}'s) is not tracked in frame {frame}"
            ));
        }
        into.insert(src, id);
    }
    let done = l.editor.promote_into(&cands, &into).map_err(err)?;
    let extended = done.iter().filter(|p| p.extended).count();
    for p in &done {
        st.draft_sources.insert(p.source_id, p.id);
    }
    if done.is_empty() {
        return Ok(Some(format!(
            "nothing new to promote in frames {frames}: every track there is labelled"
        )));
    }
    Ok(Some(format!(
        "promoted tracks in frames {frames}: {} new draft(s), {extended} extended",
        done.len() - extended
    )))
}

/// The track in this frame whose box overlaps most the object's box nearest in time (at least a
/// little): the track an object not promoted here most likely came from.
fn closest_track(
    o: &trafficscope::ground_truth::GtObject,
    frame: usize,
    cands: &[labelling::Candidate],
) -> Option<u32> {
    let near = o.boxes.iter().min_by_key(|b| b.frame.abs_diff(frame))?;
    cands
        .iter()
        .filter_map(|c| {
            let b = c.boxes.iter().find(|(f, _)| *f == frame)?.1;
            Some((c.source_id, b.iou(&near.bbox)))
        })
        .filter(|(_, iou)| *iou > 0.1)
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(id, _)| id)
}

/// Nothing labelled and no class picked: new boxes get the class the pipeline sees most (what
/// a drag draws, and what the panel and the status line show).
pub(super) fn settle_new_label(clip: &Clip, st: &mut LabelState) {
    let unlabelled = clip
        .ground_truth
        .as_ref()
        .is_none_or(|g| g.objects.is_empty());
    if unlabelled && !st.class_chosen {
        if let Some(c) = dominant_class(clip) {
            st.new_label = c;
        }
    }
}

/// The class most of the pipeline's objects have (groups left out), if it found any.
fn dominant_class(clip: &Clip) -> Option<ground_truth::Label> {
    let mut n = [0usize; 3];
    for o in clip.store.objects.values().filter(|o| !o.is_group) {
        n[o.class as usize % 3] += 1;
    }
    let most = (0..3).max_by_key(|&i| (n[i], 3 - i))?;
    let classes = trafficscope::class::Class::ALL;
    (n[most] > 0).then(|| ground_truth::Label::from(classes[most]))
}
