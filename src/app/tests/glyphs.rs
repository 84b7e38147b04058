//! Every character the app's texts use has a glyph in its fonts: egui's proportional font
//! (Ubuntu Light) has no arrows, and the parameters' help ("height > ratio·width → pedestrian")
//! showed empty boxes in their place.

use super::support::*;

#[test]
fn the_app_fonts_have_every_character_its_texts_use() {
    let mut h = bundled_harness((800.0, 600.0));
    h.run_steps(2);
    let mut texts: Vec<String> = trafficscope::params::SPECS
        .iter()
        .flat_map(|s| [s.doc.to_string(), s.unit.to_string()])
        .collect();
    texts.push(trafficscope::ground_truth::label_map::LabelMap::default().describe());
    texts.push("→ ⇒ ← ≥ ≤ × ² ³ · ° − σ α √ … – —".into());
    let font = egui::FontId::proportional(14.0);
    let ctx = h.ctx.clone();
    assert!(
        ctx.fonts_mut(|f| f.has_glyph(&font, 'a')),
        "the fonts are loaded"
    );
    for t in &texts {
        for c in t.chars().filter(|c| !c.is_ascii()) {
            assert!(
                ctx.fonts_mut(|f| f.has_glyph(&font, c)),
                "no glyph for {c:?} in {t:?}"
            );
        }
    }
}

/// Frame ranges read "frames 1–10" everywhere in the app (an en dash, as the object lists and
/// the evaluation have them): no text of the app's own writes "{a}-{b}".
#[test]
fn the_apps_frame_ranges_use_an_en_dash() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/app");
    let mut found = Vec::new();
    let mut dirs = vec![root];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n != "tests") {
                    dirs.push(p);
                }
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                for (n, line) in text.lines().enumerate() {
                    if line.contains("}-{") && !line.trim_start().starts_with("//") {
                        found.push(format!("{}:{}: {}", p.display(), n + 1, line.trim()));
                    }
                }
            }
        }
    }
    assert!(found.is_empty(), "{found:#?}");
}
