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
