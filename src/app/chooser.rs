//! The in-app file chooser, used where the native dialog cannot open: a path field with
//! completion (Tab, or a click on a suggestion), the recent folders, and a listing of the folder
//! filtered by extension, and a new folder made in it. One path field holds everything: a path
//! ending in `/` lists that folder, otherwise its parent with the name as typed.

use super::command::Command;
use super::dialogs::{Mode, Purpose};
use std::path::{Path, PathBuf};

/// Suggestions shown under the path field.
const SUGGESTIONS: usize = 6;

/// One entry of a folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub name: String,
    pub is_dir: bool,
}

/// The chooser's state while it is open.
#[derive(Debug, Clone)]
pub struct Chooser {
    pub purpose: Purpose,
    /// The path field.
    pub text: String,
    /// Which of the purpose's filters applies.
    pub filter: usize,
    /// The folder listed, and its entries (read again when the folder changes).
    listed: Option<(PathBuf, Result<Vec<Entry>, String>)>,
    pub error: Option<String>,
    /// Put the keyboard focus in the path field (when opened, after a completion).
    focus: bool,
    /// The name field of "New folder", while it is open.
    pub new_folder: Option<String>,
    /// When a click last entered a folder (the input's time): the second click of a double
    /// click on a folder lands on whatever is listed there next, and is not a pick.
    entered_at: Option<f64>,
}

fn dir_text(p: &Path) -> String {
    let s = p.display().to_string();
    if s.ends_with(std::path::MAIN_SEPARATOR) {
        s
    } else {
        format!("{s}{}", std::path::MAIN_SEPARATOR)
    }
}

/// `~` at the start is the home folder.
fn expand(text: &str) -> PathBuf {
    let t = text.trim();
    if let Some(rest) = t.strip_prefix('~') {
        if let Some(home) = std::env::var_os("HOME") {
            return PathBuf::from(format!("{}{rest}", PathBuf::from(home).display()));
        }
    }
    PathBuf::from(t)
}

impl Chooser {
    pub fn new(purpose: Purpose, proposed: &Path) -> Self {
        let text = if purpose.mode() == Mode::Save {
            proposed.display().to_string()
        } else {
            dir_text(proposed)
        };
        Self {
            purpose,
            text,
            filter: 0,
            listed: None,
            error: None,
            focus: true,
            new_folder: None,
            entered_at: None,
        }
    }

    /// Makes the folder named in the "New folder" field inside the folder listed and goes into
    /// it (keeping the file name typed, for a save); or says why not.
    pub fn create_folder(&mut self) {
        let name = self.new_folder.as_deref().unwrap_or("").trim().to_string();
        let (dir, partial) = self.split();
        let bad = name.is_empty()
            || name == "."
            || name == ".."
            || name.contains('/')
            || name.contains(std::path::MAIN_SEPARATOR);
        let path = dir.join(&name);
        let refused = if bad {
            Some("Type a name for the new folder (without /).".to_string())
        } else if path.exists() {
            let what = if path.is_dir() { "a folder" } else { "a file" };
            Some(format!(
                "There is already {what} named \"{name}\" in {}.",
                dir.display()
            ))
        } else if !trafficscope::files::dir_writable_by_user(&dir) || !dir.is_dir() {
            Some(format!(
                "Cannot make a folder in {}: you cannot write there.",
                dir.display()
            ))
        } else {
            std::fs::create_dir(&path)
                .err()
                .map(|e| format!("Cannot make the folder {}: {e}", path.display()))
        };
        if let Some(e) = refused {
            self.error = Some(e);
            return;
        }
        self.text = if self.purpose.mode() == Mode::Save && !partial.is_empty() {
            path.join(partial).display().to_string()
        } else {
            dir_text(&path)
        };
        self.listed = None;
        self.new_folder = None;
        self.error = None;
        self.focus = true;
    }

    /// The folder listed and the start of a name typed in it.
    pub fn split(&self) -> (PathBuf, String) {
        let t = self.text.trim();
        if t.is_empty() {
            return (PathBuf::from("."), String::new());
        }
        if t.ends_with('/') || t.ends_with(std::path::MAIN_SEPARATOR) {
            return (expand(t), String::new());
        }
        let p = expand(t);
        match (p.parent(), p.file_name()) {
            (Some(d), Some(n)) => {
                let d = if d.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    d.to_path_buf()
                };
                (d, n.to_string_lossy().into_owned())
            }
            _ => (p, String::new()),
        }
    }

    fn matches_filter(&self, e: &Entry) -> bool {
        if e.is_dir {
            return true;
        }
        let filters = self.purpose.filters();
        let Some((_, exts)) = filters.get(self.filter) else {
            return true;
        };
        if self.purpose.mode() == Mode::Folder {
            return false;
        }
        exts.is_empty()
            || Path::new(&e.name)
                .extension()
                .map(|x| x.to_string_lossy().to_ascii_lowercase())
                .is_some_and(|x| exts.contains(&x.as_str()))
    }

    /// The entries of the folder listed, filtered: folders first, then files, by name.
    pub fn entries(&mut self) -> Result<Vec<Entry>, String> {
        let (dir, _) = self.split();
        if self.listed.as_ref().map(|(d, _)| d) != Some(&dir) {
            self.listed = Some((dir.clone(), read_dir(&dir)));
        }
        let all = match self.listed.as_ref().map(|(_, e)| e.clone()) {
            Some(e) => e?,
            None => Vec::new(),
        };
        Ok(all.into_iter().filter(|e| self.matches_filter(e)).collect())
    }

    /// The entries whose names start with the name typed (hidden ones only when asked for).
    pub fn suggestions(&mut self) -> Vec<Entry> {
        let (_, partial) = self.split();
        let all = self.entries().unwrap_or_default();
        all.into_iter()
            .filter(|e| {
                e.name.starts_with(&partial)
                    && (partial.starts_with('.') || !e.name.starts_with('.'))
            })
            .collect()
    }

    /// Tab: the name typed completed as far as all suggestions agree (a single folder: into it).
    pub fn complete(&mut self) {
        let (dir, partial) = self.split();
        let s = self.suggestions();
        let Some(first) = s.first() else {
            return;
        };
        let mut common = first.name.clone();
        for e in &s[1..] {
            while !e.name.starts_with(&common) {
                common.pop();
            }
        }
        if s.len() == 1 && first.is_dir {
            self.text = dir_text(&dir.join(&first.name));
        } else if common.len() > partial.len() {
            self.text = dir.join(common).display().to_string();
        }
        self.focus = true;
    }

    /// A click on an entry: a folder is entered, a file's path goes into the field.
    pub fn pick(&mut self, e: &Entry) {
        let (dir, _) = self.split();
        self.text = if e.is_dir {
            dir_text(&dir.join(&e.name))
        } else {
            dir.join(&e.name).display().to_string()
        };
        self.error = None;
    }

    /// The path to use, or why not (a folder typed to be opened as a file is entered).
    pub fn accept(&mut self) -> Option<PathBuf> {
        let p = expand(&self.text);
        let mode = self.purpose.mode();
        if p.as_os_str().is_empty() {
            self.error = Some("Type or pick a path.".into());
            return None;
        }
        if p.is_dir() && mode != Mode::Folder {
            self.text = dir_text(&p);
            return None;
        }
        match mode {
            Mode::Folder if !p.is_dir() => {
                let (dir, _) = self.split();
                if dir.is_dir() {
                    return Some(dir);
                }
                self.error = Some(format!("There is no folder {}.", p.display()));
                None
            }
            Mode::Open if !p.is_file() => {
                self.error = Some(format!("There is no file {}.", p.display()));
                None
            }
            Mode::Save => match p.parent().filter(|d| !d.as_os_str().is_empty()) {
                Some(d) if !d.is_dir() => {
                    self.error = Some(format!("There is no folder {}.", d.display()));
                    None
                }
                _ => Some(p),
            },
            _ => Some(p),
        }
    }
}

fn read_dir(dir: &Path) -> Result<Vec<Entry>, String> {
    let rd = std::fs::read_dir(dir).map_err(|e| format!("Cannot list {}: {e}", dir.display()))?;
    let mut v: Vec<Entry> = rd
        .filter_map(|e| e.ok())
        .map(|e| Entry {
            name: e.file_name().to_string_lossy().into_owned(),
            is_dir: e.path().is_dir(),
        })
        .collect();
    v.sort_by(|a, b| b.is_dir.cmp(&a.is_dir).then_with(|| a.name.cmp(&b.name)));
    Ok(v)
}

/// The folders offered as shortcuts: recent ones, the clip's, the working folder, home; each
/// once (a folder reached by two paths is one: they are compared, and shown, canonical), and
/// only those still there.
fn shortcut_dirs(recent_dirs: &[PathBuf], clip_path: Option<&Path>) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = recent_dirs.to_vec();
    if let Some(d) = clip_path.and_then(|p| p.parent()) {
        v.push(d.to_path_buf());
    }
    v.extend(std::env::current_dir().ok());
    v.extend(std::env::var_os("HOME").map(PathBuf::from));
    let mut seen: Vec<PathBuf> = Vec::new();
    for d in v {
        let d = if d.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            d
        };
        if let Ok(c) = std::fs::canonicalize(&d) {
            if c.is_dir() && !seen.contains(&c) {
                seen.push(c);
            }
        }
    }
    seen
}

/// A shortcut's name: the folder's, with its parent's when another shortcut has the same name.
fn chip_name(d: &Path, dirs: &[PathBuf]) -> String {
    let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
    let Some(n) = name(d) else {
        return d.display().to_string();
    };
    let clash = dirs.iter().filter(|o| name(o).as_ref() == Some(&n)).count() > 1;
    match d.parent().and_then(name).filter(|_| clash) {
        Some(parent) => format!("{parent}/{n}"),
        None => n,
    }
}

/// Shows the chooser while one is open; a path accepted queues its command.
pub fn chooser_ui(
    chooser: &mut Option<Chooser>,
    recent_dirs: &[PathBuf],
    clip_path: Option<&Path>,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    let Some(mut ch) = chooser.take() else {
        return;
    };
    let dirs = shortcut_dirs(recent_dirs, clip_path);
    let mut outcome: Option<Option<PathBuf>> = None;
    let modal = egui::Modal::new(egui::Id::unique("file-chooser")).show(ui.ctx(), |ui| {
        let w = (ui.ctx().content_rect().width() - 40.0).clamp(300.0, 640.0);
        ui.set_width(w);
        ui.heading(ch.purpose.title());
        outcome = body_ui(&mut ch, &dirs, ui);
    });
    // Closed by Cancel or Escape, not by a click beside it.
    let escape = modal.is_top_modal && ui.input(|i| i.key_pressed(egui::Key::Escape));
    // Escape closes the "New folder" field first, then the chooser.
    if escape && outcome.is_none() {
        if ch.new_folder.take().is_some() {
            ch.error = None;
        } else {
            outcome = Some(None);
        }
    }
    match outcome {
        // Its folder is remembered where the command is applied (as for the native dialog).
        Some(Some(p)) => cmds.push(Command::Chosen(ch.purpose, p)),
        Some(None) => {}
        None => *chooser = Some(ch),
    }
}

/// The field, the shortcuts, the listing and the buttons. `Some(Some(path))`: accepted,
/// `Some(None)`: cancelled.
fn body_ui(ch: &mut Chooser, dirs: &[PathBuf], ui: &mut egui::Ui) -> Option<Option<PathBuf>> {
    let mut outcome = None;
    ui.horizontal(|ui| {
        let label = ui.label("Path:");
        let tab = ui.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Tab));
        let field = egui::TextEdit::singleline(&mut ch.text)
            .desired_width(ui.available_width())
            .lock_focus(true);
        let r = ui.add(field).labelled_by(label.id);
        if ch.focus {
            r.request_focus();
            ch.focus = false;
        }
        if r.has_focus() && tab {
            ch.complete();
        }
        let enter = ui.input(|i| i.key_pressed(egui::Key::Enter));
        if (r.lost_focus() || r.has_focus()) && enter {
            if let Some(p) = ch.accept() {
                outcome = Some(Some(p));
            }
            ch.focus = true;
        }
    });
    suggestions_ui(ch, ui);
    ui.horizontal_wrapped(|ui| {
        ui.label("Folders:");
        for d in dirs {
            let name = chip_name(d, dirs);
            if ui
                .small_button(name)
                .on_hover_text(d.display().to_string())
                .clicked()
            {
                ch.text = dir_text(d);
                ch.focus = true;
            }
        }
    });
    let filters = ch.purpose.filters();
    if !filters.is_empty() {
        ui.horizontal(|ui| {
            ui.label("Show:");
            for (i, (name, exts)) in filters.iter().enumerate() {
                let text = if exts.is_empty() {
                    name.clone()
                } else {
                    format!("{name} (.{})", exts.join(", ."))
                };
                ui.radio_value(&mut ch.filter, i, text);
            }
        });
    }
    ui.separator();
    if let Some(p) = listing_ui(ch, ui) {
        outcome = Some(Some(p));
    }
    ui.separator();
    if let Some(e) = &ch.error {
        ui.colored_label(super::theme::ERROR_TEXT, e);
    }
    ui.horizontal(|ui| {
        let ok = match ch.purpose.mode() {
            Mode::Open => "Open",
            Mode::Save => "Save",
            Mode::Folder => "Choose this folder",
        };
        if ui.button(ok).clicked() {
            if let Some(p) = ch.accept() {
                outcome = Some(Some(p));
            }
        }
        if ui.button("Cancel").clicked() {
            outcome = Some(None);
        }
        if ch.purpose.mode() == Mode::Save && expand(&ch.text).is_file() {
            ui.label("(replaces the file)");
        }
    });
    outcome
}

/// What the name typed so far could become (Tab takes the common part).
fn suggestions_ui(ch: &mut Chooser, ui: &mut egui::Ui) {
    let (_, partial) = ch.split();
    if partial.is_empty() {
        return;
    }
    let s = ch.suggestions();
    if s.is_empty() || (s.len() == 1 && s[0].name == partial) {
        return;
    }
    ui.horizontal_wrapped(|ui| {
        ui.weak("Tab completes:");
        for e in s.iter().take(SUGGESTIONS) {
            let name = if e.is_dir {
                format!("{}/", e.name)
            } else {
                e.name.clone()
            };
            if ui.small_button(name).clicked() {
                ch.pick(e);
                ch.focus = true;
            }
        }
        if s.len() > SUGGESTIONS {
            ui.weak(format!("… {} more", s.len() - SUGGESTIONS));
        }
    });
}

/// The folder's entries: a click enters a folder or takes a file, a double click opens it.
fn listing_ui(ch: &mut Chooser, ui: &mut egui::Ui) -> Option<PathBuf> {
    let (dir, partial) = ch.split();
    let entries = ch.entries();
    let mut chosen = None;
    let mut opened = false;
    ui.horizontal(|ui| {
        ui.strong(dir.display().to_string());
        if let Some(up) = std::fs::canonicalize(&dir)
            .ok()
            .and_then(|d| d.parent().map(Path::to_path_buf))
        {
            if ui.small_button("Up").clicked() {
                ch.text = dir_text(&up);
            }
        }
        if ch.new_folder.is_none() && ui.small_button("New folder").clicked() {
            ch.new_folder = Some(String::new());
            opened = true;
        }
    });
    new_folder_ui(ch, opened, ui);
    let h = (ui.ctx().content_rect().height() * 0.45).clamp(80.0, 320.0);
    egui::ScrollArea::vertical()
        .id_salt("chooser-listing")
        .max_height(h)
        .auto_shrink([false, false])
        .show(ui, |ui| match entries {
            Err(e) => {
                ui.colored_label(super::theme::ERROR_TEXT, e);
            }
            Ok(list) if list.is_empty() => {
                ui.weak("(nothing here matches)");
            }
            Ok(list) => {
                let now = ui.input(|i| i.time);
                let delay = ui.ctx().options(|o| o.input_options.max_double_click_delay);
                let just_entered = ch.entered_at.is_some_and(|t| now - t <= delay);
                for e in list {
                    let text = if e.is_dir {
                        format!("{}/", e.name)
                    } else {
                        e.name.clone()
                    };
                    let r = ui.selectable_label(!e.is_dir && e.name == partial, text);
                    if just_entered {
                        // The rest of a double click on the folder: nothing picked in it.
                    } else if r.double_clicked() && !e.is_dir {
                        ch.pick(&e);
                        chosen = ch.accept();
                    } else if r.clicked() {
                        ch.pick(&e);
                        if e.is_dir {
                            ch.entered_at = Some(now);
                        }
                    }
                }
            }
        });
    chosen
}

/// The "New folder" row: a name, Create (or Enter) and Cancel.
fn new_folder_ui(ch: &mut Chooser, opened: bool, ui: &mut egui::Ui) {
    let Some(mut name) = ch.new_folder.take() else {
        return;
    };
    let mut keep = true;
    ui.horizontal(|ui| {
        let label = ui.label("Folder name:");
        let r = ui
            .add(egui::TextEdit::singleline(&mut name).desired_width(200.0))
            .labelled_by(label.id);
        if opened {
            r.request_focus();
        }
        let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        let create = ui.button("Create").clicked() || enter;
        if ui.button("Cancel").clicked() {
            keep = false;
            ch.error = None;
        }
        ch.new_folder = keep.then(|| name.clone());
        if create {
            ch.create_folder();
        }
    });
}
