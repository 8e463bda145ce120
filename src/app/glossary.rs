#![forbid(unsafe_code)]
//! The glossary: one sentence for every symbol and term the screen shows, given as the hover
//! text of wherever it appears, and all together in the glossary window (the toolbar's
//! "Glossary"). The glossary of docs/app.md says the same.

use egui::{Response, WidgetText};

/// A symbol or term of the screen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Term {
    /// `u`, the uniform number of a decision.
    U,
    /// `μt`, the extinction.
    SigmaT,
    /// `μmaj`, the majorant.
    Majorant,
    /// `μn`, the density of fictitious particles.
    SigmaN,
    /// Fictitious (null) particles.
    Fictitious,
    /// A tentative collision.
    Tentative,
    /// A null collision.
    Null,
    /// A real collision.
    Real,
    /// A lookup of `μt`.
    Lookup,
    /// `μc`, the control.
    Control,
    /// `μr`, the residual.
    Residual,
    /// A component of an overlapping medium.
    Component,
    /// The walk's weight `w`.
    Weight,
    /// `T(L)`, the transmittance.
    Transmittance,
    /// The photon leaving at `L`.
    Escape,
    /// `σ`, one standard error.
    Sigma,
    /// Whether the sample variance can be trusted.
    VarianceTrust,
    /// `∫μt / ∫μmaj`.
    Efficiency,
    /// `∫μmaj`, tentative collisions per crossing.
    PerCrossing,
    /// A control sample `tc` of decomposition tracking.
    ControlSample,
    /// A step of ray marching.
    Step,
    /// A point where a transmittance estimator looks `μt` up without flying there.
    Evaluation,
    /// The photon, the black triangle on the axis.
    Photon,
    /// The point light of a light scene.
    Light,
    /// A drag handle.
    Handle,
    /// Markers of earlier walks.
    EarlierWalks,
    /// An event of a replayed trace that the scene contradicts.
    Contradicted,
    /// The frame time.
    Frame,
    /// The accumulation's rate, in total and per core.
    WalkRate,
    /// Freehand paint.
    Paint,
}

impl Term {
    /// Every term, in the order the glossary window lists them.
    pub const ALL: &'static [Self] = &[
        Self::SigmaT,
        Self::Majorant,
        Self::SigmaN,
        Self::Fictitious,
        Self::Tentative,
        Self::U,
        Self::Real,
        Self::Null,
        Self::Escape,
        Self::Transmittance,
        Self::Weight,
        Self::Lookup,
        Self::PerCrossing,
        Self::Efficiency,
        Self::Sigma,
        Self::VarianceTrust,
        Self::Control,
        Self::Residual,
        Self::ControlSample,
        Self::Component,
        Self::Step,
        Self::Evaluation,
        Self::Photon,
        Self::Light,
        Self::Handle,
        Self::EarlierWalks,
        Self::Contradicted,
        Self::Paint,
        Self::WalkRate,
        Self::Frame,
    ];

    /// The term as the screen writes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::U => "u",
            Self::SigmaT => "μt, extinction",
            Self::Majorant => "μmaj, majorant",
            Self::SigmaN => "μn",
            Self::Fictitious => "fictitious particles",
            Self::Tentative => "tentative collision",
            Self::Null => "null collision",
            Self::Real => "real collision",
            Self::Lookup => "lookup",
            Self::Control => "μc, control",
            Self::Residual => "μr, residual",
            Self::Component => "component",
            Self::Weight => "w, weight",
            Self::Transmittance => "T(L), transmittance",
            Self::Escape => "escape",
            Self::Sigma => "σ, standard error",
            Self::VarianceTrust => "variance trusted / unreliable",
            Self::Efficiency => "tightness",
            Self::PerCrossing => "tentative collisions per crossing",
            Self::ControlSample => "tc, control sample",
            Self::Step => "+ step",
            Self::Evaluation => "evaluation point",
            Self::Photon => "the photon (black triangle)",
            Self::Light => "point light (star)",
            Self::Handle => "drag handle (square)",
            Self::EarlierWalks => "earlier walks, faded",
            Self::Contradicted => "contradicted by the scene (red cross)",
            Self::Frame => "frame",
            Self::WalkRate => "walks/s",
            Self::Paint => "paint μt freehand",
        }
    }

    /// The term in one sentence.
    pub fn meaning(self) -> &'static str {
        match self {
            Self::U => {
                "u: a uniform random number in [0,\u{a0}1), drawn afresh at each tentative collision; \
                 the collision is real when u·μmaj < μt, null otherwise."
            }
            Self::SigmaT => {
                "μt(t), the extinction coefficient: the chance per unit length that the photon \
                 hits real matter (absorbing μa plus scattering μs)."
            }
            Self::Majorant => {
                "μmaj(t), the majorant: a simpler extinction, at least μt everywhere when it \
                 bounds, from which tentative collisions are drawn at distances ~ Exp(μmaj)."
            }
            Self::SigmaN => {
                "μn = μmaj − μt, the density of fictitious particles: added so that real plus \
                 fictitious matter is the simple μmaj."
            }
            Self::Fictitious => {
                "Fictitious (null) particles change nothing physical: a collision with one leaves \
                 the photon's direction and energy as they were, so adding them keeps every \
                 answer exact."
            }
            Self::Tentative => {
                "A tentative collision: a point drawn from the majorant alone (a step ~ Exp(μmaj) \
                 from the last one), then found real with probability μt/μmaj, else null."
            }
            Self::Null => {
                "A null collision: the tentative collision hit a fictitious particle; the photon \
                 goes on from there unchanged."
            }
            Self::Real => {
                "A real collision: the photon hit real matter and is absorbed or scattered; its \
                 free path ends there."
            }
            Self::Lookup => {
                "A lookup: one evaluation of μt(t), the costly part of a renderer's walk (a \
                 texture or grid fetch); lookups per walk is the cost."
            }
            Self::Control => {
                "μc(t), the control: a simple extinction at most μt whose part of the \
                 transmittance, exp(−∫μc), is known without sampling (decomposition and residual \
                 ratio tracking)."
            }
            Self::Residual => {
                "μr = μt − μc, the residual: what is left of μt after the control; residual \
                 methods walk only it, under its own majorant μmaj − μc."
            }
            Self::Component => {
                "A component: one of several media that overlap on the ray (fog and a cloud, \
                 say); μt is their sum, and each may have its own majorant."
            }
            Self::Weight => {
                "w, the walk's weight: its running estimate; ratio tracking multiplies it by \
                 (1 − μt/μmaj) at each tentative collision instead of ending the walk."
            }
            Self::Transmittance => {
                "T(L) = exp(−∫μt over [0, L]), the transmittance: the probability that the photon \
                 crosses the whole ray with no real collision."
            }
            Self::Escape => {
                "Escape: the photon reached L with no real collision; the weighted fraction of \
                 walks that escape estimates T(L)."
            }
            Self::Sigma => {
                "σ, one standard error of the mean, √(variance / walks). \"σ\u{a0}off\" counts it in \
                 the exact σ where the variance has a closed form, else in the sample's: an \
                 estimate more than 4σ from the exact answer is almost surely biased."
            }
            Self::VarianceTrust => {
                "Whether the sample variance can be trusted. Unreliable when a few walks carry it: \
                 VOV = Σd⁴/(Σd²)² − 1/N above 0.1, one walk holding over 25 % of Σd² (d = a walk's \
                 estimate minus the mean), or every walk alike while the exact answer differs. A \
                 heavy tail (an infinite variance) or a rare event seen too few times does this: \
                 σ then means nothing, and the comparison does not rank by it."
            }
            Self::Efficiency => {
                "Tightness ∫μt/∫μmaj: the share of tentative collisions that are real; 1 is a \
                 tight majorant, and lower means lookups spent on null collisions. (A method's \
                 efficiency is another figure: 1/(variance × lookups).)"
            }
            Self::PerCrossing => {
                "∫μmaj: the tentative collisions of a walk that crosses all of [0, L]; a walk that \
                 ends early at a real collision makes fewer, so lookups per walk is smaller."
            }
            Self::ControlSample => {
                "tc, the control sample: a distance drawn from the control μc alone \
                 (decomposition tracking); the shorter of tc and the residual walk's collision \
                 wins."
            }
            Self::Step => {
                "+ step: a step of ray marching or regular tracking, where μt is looked up; ray \
                 marching sums μt·Δt over them, so a feature between two steps is missed."
            }
            Self::Evaluation => {
                "An evaluation point: where a transmittance estimator looks μt up without the \
                 photon flying there (a power-series term's random point, a tooth of a \
                 ray-marching comb); drawn on the μt curve."
            }
            Self::Photon => {
                "The photon: the black triangle on the t axis, where the walk has reached. It \
                 flies to each tentative collision while that one is tested. A method that only \
                 reads μt at points it picks (a power series, unbiased ray marching) has none."
            }
            Self::Light => {
                "The point light: the star above the ray, at distance D from it, its foot on the \
                 ray at t = t_l; the light's methods draw distances toward it and estimate L_ss, \
                 its light scattered once along the ray toward t = 0. Drag the star to move it."
            }
            Self::Handle => {
                "A drag handle: a square on the majorant or a dot on μt; drag it to edit. Handles \
                 show only where they can be told apart (hover, or fewer points)."
            }
            Self::Contradicted => {
                "A red cross on an event of a replayed trace (nullscope open SCENE --trace): the \
                 scene contradicts what the user's code recorded there: a μt other than the \
                 scene's (a lookup bug), a μmaj below μt, a decision its u makes impossible, a t \
                 off the ray or behind the event before, a weight off the method's rule, or an \
                 event after the walk ended. The caption says which."
            }
            Self::EarlierWalks => {
                "Earlier walks, faded: the collisions of the last few walks, paler with age, so \
                 that their spread shows; the setting beside the legend turns them off."
            }
            Self::Frame => {
                "frame: the time to draw the last frame, in milliseconds, and, while walks \
                 accumulate, the share of it the app's own thread spent collecting them (or \
                 running them, where there are no worker threads). Under 16 ms keeps the app at 60 \
                 frames a second."
            }
            Self::WalkRate => {
                "walks/s: the walks accumulated per second by every worker thread together; the \
                 figure per CPU-second is what one core does: a worker's walks per second of \
                 its own CPU time. The workers share the cores with the app and the rest of the \
                 machine, so the total is workers × that figure × the share of the time they \
                 ran. Run-many starts one worker per core."
            }
            Self::Paint => {
                "paint μt freehand: when on, a drag across the plot draws the selected component's \
                 profile as a freehand curve."
            }
        }
    }
}

/// `response` with `term`'s meaning as its hover text (and its accessible description).
pub fn explained(response: Response, term: Term) -> Response {
    response.on_hover_text(term.meaning())
}

/// A label that explains `term` on hover.
pub fn term_ui(ui: &mut egui::Ui, text: impl Into<WidgetText>, term: Term) -> Response {
    explained(
        ui.add(egui::Label::new(text).sense(egui::Sense::hover())),
        term,
    )
}

/// A hover region over something painted by hand (a legend entry, the gauge): named `label` for
/// screen readers and the UI tests, and explaining `term` on hover.
pub fn explain_rect(ui: &egui::Ui, rect: egui::Rect, label: &str, term: Term) -> Response {
    let id = ui.scope_id().with(("glossary", label));
    let response = ui.interact(rect, id, egui::Sense::hover());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::accesskit::Role::Label, true, label));
    explained(response, term)
}

/// The id of the window's area ("Glossary"), for the layout check of the tests.
pub const WINDOW_ID: &str = "glossary window";

/// The glossary window's state.
#[derive(Default)]
pub struct GlossaryWindow {
    /// Whether it is open.
    pub open: bool,
}

impl GlossaryWindow {
    /// Draws the window when it is open.
    pub fn ui(&mut self, ctx: &egui::Context) {
        let Self { open } = self;
        egui::Window::new("Glossary")
            .constrain_to(super::window_area::get(ctx))
            .id(egui::Id::unique(WINDOW_ID))
            .open(open)
            .default_width(520.0)
            .default_height(460.0)
            .show(ctx, |ui| {
                let room = ui.available_height();
                let scroll = egui::ScrollArea::vertical().id_salt("glossary");
                super::scroll_note::scroll_with_note_ui(ui, scroll, room, |ui| {
                    for &term in Term::ALL {
                        ui.horizontal_wrapped(|ui| {
                            ui.label(egui::RichText::new(term.name()).strong());
                            ui.label(term.meaning());
                        });
                        ui.add_space(2.0);
                    }
                    ui.separator();
                    ui.label(egui::RichText::new("The methods").heading());
                    for &method in nullscope_core::Method::ALL {
                        let info = method.info();
                        ui.horizontal_wrapped(|ui| {
                            ui.label(egui::RichText::new(info.name).strong());
                            ui.label(format!(
                                "{} ({})",
                                info.summary,
                                method_tags(info).join(", ")
                            ));
                        });
                        ui.add_space(2.0);
                    }
                });
            });
    }
}

/// What kind of method it is, in a few words each: its family, and whether it needs a bounding
/// majorant, weights its samples, uses the control, or is biased by construction.
pub fn method_tags(info: &nullscope_core::MethodInfo) -> Vec<&'static str> {
    let mut tags = vec![match info.family {
        nullscope_core::Family::FreePath => "samples free paths",
        nullscope_core::Family::Transmittance => "estimates T(L) only",
        nullscope_core::Family::Light => {
            "estimates L_ss, the light singly scattered toward the eye"
        }
    }];
    if info.needs_bound {
        tags.push("needs a bounding majorant");
    }
    if info.weighted {
        tags.push("weighted samples");
    }
    if info.uses_control {
        tags.push("uses the control μc");
    }
    if info.biased {
        tags.push("biased by construction");
    }
    tags
}

/// What the symbols of a method's caption, settings and figures mean, in one or two sentences:
/// shown under the method's name, where a student reads them.
pub fn method_symbols(method: nullscope_core::Method) -> &'static str {
    use nullscope_core::Method;
    match method {
        Method::Analytic => {
            "u is a uniform number in [0,\u{a0}1); in a homogeneous medium the free path is exactly \
             t = −ln(1−u)/μt."
        }
        Method::Regular => {
            "u is a uniform number in [0,\u{a0}1); the walk adds ∫μt over each piece of the profile \
             until it passes −ln(1−u), and solves for t inside that piece: exact, no majorant."
        }
        Method::RayMarching => {
            "u is a uniform number in [0,\u{a0}1); the walk adds μt at each step's midpoint times h \
             until it passes −ln(1−u). What the midpoints miss between them is its bias."
        }
        Method::Delta => {
            "A tentative collision lies a distance −ln(1−v)/μmaj further on; a second uniform \
             u in [0,\u{a0}1) makes it real if u·μmaj < μt, else null (μn = μmaj − μt). Each lookup \
             reads μt once."
        }
        Method::WeightedDelta => {
            "A tentative collision lies −ln(1−v)/μmaj further on; u in [0,\u{a0}1) picks real with \
             probability μt/(μt+|μn|), μn = μmaj − μt (negative where μmaj < μt), and w is multiplied by \
             ±(μt+|μn|)/μmaj, the sign of the branch's μ. Where μmaj bounds μt, w stays 1."
        }
        Method::Decomposition => {
            "μt = μc + μr: the control μc (constant per cell) gets an exact free path tc, the \
             residual μr = μt − μc is delta-tracked under the residual majorant μmaj − μc (real if \
             μc + u·(μmaj − μc) < μt), and the nearer of the two collisions is the walk's."
        }
        Method::Overlapping => {
            "Each component (one term of the sum μt = μt,0 + μt,1 + …) is delta-tracked on its \
             own majorant grid; the nearest real collision wins, so its kind is that component's."
        }
        Method::Ratio => {
            "It draws tentative collisions at −ln(1−v)/μmaj and decides none: the weight w \
             (its estimate of T(L)) is multiplied by 1 − μt/μmaj, the null probability, at each."
        }
        Method::ResidualRatio => {
            "μc is a control, constant per cell: T(L) = exp(−∫μc) × the ratio-tracked \
             transmittance of the residual μr = μt − μc under μmaj − μc; w starts at exp(−∫μc)."
        }
        Method::NextFlightDelta => {
            "Next-flight: at the start and at each null collision t_i, it adds the majorant's \
             own transmittance T_μmaj(t_i, L) = exp(−∫μmaj from t_i to L), weighted by the \
             ratio so far. u, v as in delta tracking."
        }
        Method::NextFlightRatio => {
            "Next-flight over ratio tracking: at the start and at each tentative collision t_i \
             it adds w·T_μmaj(t_i, L), T_μmaj = exp(−∫μmaj from t_i to L), w the ratio weight."
        }
        Method::PseriesRatio => {
            "τmaj = ∫μmaj. It draws K ~ Poisson(τmaj) points x_j with density μmaj/τmaj and multiplies \
             (1 − μt(x_j)/μmaj) over them: ratio tracking written as a power series."
        }
        Method::PseriesCumulative => {
            "τmaj = ∫μmaj. T = e^(−τmaj) Σ_k W_k, W_k the k-th term of the series in (μmaj − μt); a \
             Russian roulette stops the sum, each term divided by P(reach k) to stay unbiased."
        }
        Method::PseriesCmf => {
            "τmaj = ∫μmaj. Every term of the power series up to the CMF threshold (where the \
             Poisson(τmaj) cumulative mass function reaches --cmf) is summed, then a roulette with \
             survival τmaj/k goes on."
        }
        Method::UnbiasedRayMarching => {
            "τ = ∫μt is the optical depth, T = e^(−τ). A comb is M evenly spaced points with one \
             random offset; X_i = −(L/M) Σ μt at its points estimates −τ, but e^X is biased. N \
             more combs remove the bias: N = 0 with probability p_Z, else N is at least 2 (never \
             1), and a roulette goes on to comb k ≥ 3 with probability min(1, c/k); the \
             symmetric means m_k (averages of products of k of the differences X_j − X_i) \
             weight them. M = 0 picks M from τc = ∫μc, the control's optical depth: the more \
             depth, the more points a comb needs to resolve μt."
        }
        Method::MarchedExp => {
            "A comb is M evenly spaced points with one random offset; X = −(L/M) Σ μt at its \
             points, and T ≈ e^X, biased upwards (E[e^X] ≥ e^(E[X]))."
        }
        Method::Spectral => {
            "Per channel λ: μa,λ absorbing, μs,λ scattering, μn,λ = μmaj − μt,λ null. At each \
             tentative collision one u picks a (absorption), s or n with probabilities \
             P(a), P(s), P(n) in proportion to the scheme's mix of μx (x = a, s, n): max over channels, average, or \
             history (average of μx·w); each channel's weight w is × μx/(μmaj·P(x))."
        }
        Method::Hero => {
            "The hero channel, drawn at random, is delta-tracked (u·μmaj < μt,hero is real); the \
             other channels' weights follow by the balance heuristic over the three channels."
        }
        Method::LightDelta => {
            "L_ss is the light scattered once toward the eye. Delta tracking finds a real \
             collision y and scores α·f(y): α = μs/μt the albedo, f(y) = I/(4π r²) with r the \
             distance from y to the light of intensity I (isotropic scattering)."
        }
        Method::LightWeightedDelta => {
            "L_ss by weighted delta tracking: the score at the real collision y is w·α·f(y), \
             α = μs/μt the albedo, f(y) = I/(4π r²), I the light's intensity and r its distance \
             from y."
        }
        Method::Equiangular => {
            "y is drawn with p(y) proportional to 1/r², r its distance from the light, D the light's distance \
             from the ray (the equiangular pdf); T(y) is ratio-tracked as T_est, and the score \
             is T_est·μs(y)·f(y)/p(y), μs = α·μt (α the albedo), f(y) = I/(4π r²), I the \
             light's intensity."
        }
        Method::LightTracking => {
            "The distance pdf p(y) (--pdf) is a free choice; the course's weighted tracking \
             scores w·T_μmaj·μs·f/p at a point y drawn from p, μs = α·μt (α the albedo), f(y) = \
             I/(4π r²), I the light's intensity and r its distance from y."
        }
        Method::LightMis => {
            "One sample of free-path or equiangular sampling, each with probability ½, weighted \
             by the MIS heuristic over both pdfs: μs = α·μt (α the albedo), f(y) = I/(4π r²), I \
             the light's intensity and r its distance from y."
        }
    }
}
