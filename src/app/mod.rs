//! The egui explorer.

/// Opens the app window.
pub fn run() -> anyhow::Result<()> {
    let options = eframe::NativeOptions::default();
    eframe::run_native(
        "nullscope",
        options,
        Box::new(|_cc| Ok(Box::new(Placeholder))),
    )
    .map_err(|error| anyhow::anyhow!("the window could not open: {error}"))
}

struct Placeholder;

impl eframe::App for Placeholder {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        ui.label("nullscope");
    }
}
