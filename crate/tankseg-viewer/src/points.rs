//! The cloud as GL points: one vertex per point (position, label), coloured in the shader from the
//! class palette, by height, by the file's colours or by the deviation from the plate; hidden
//! classes are moved out of the clip volume. The cutaway hides
//! each hull plate while the camera is outside it, so the inside of the tank is seen from anywhere.

use crate::lod::{Eye, Lod};
use crate::ColourMode;
use tankseg_core::Class;
use three_d::{Camera, Context, DepthTest, Program, RenderStates, VertexBuffer};

/// What the layer draws, per point in input order.
#[derive(Clone, Copy)]
pub struct Cloud<'a> {
    pub positions: &'a [f32],
    pub labels: &'a [u8],
    /// m, NaN off plates.
    pub deviation: Option<&'a [f32]>,
    /// The deviation's change since a previous survey, m, NaN where not compared.
    pub change: Option<&'a [f32]>,
}

/// Class slots ([`Class::slot`]): labels 0–10, then 11 for noise.
const SLOTS: usize = Class::ALL.len();

/// The shader's constants, from the types they stand for: the palette's slots, the noise slot and
/// the last other label code ([`Class::slot_of_code`]), the hull plates' labels (1 to their count),
/// and the colour modes ([`ColourMode`]).
fn shader_constants() -> String {
    let last_code = Class::ALL
        .iter()
        .filter(|&&c| c != Class::Noise)
        .map(|c| c.code())
        .max()
        .unwrap_or(0);
    format!(
        "#define SLOTS {SLOTS}\n#define NOISE_SLOT {}u\n#define LAST_CODE {last_code}u\n\
         #define HULL_PLATES {}\n#define MODE_HEIGHT {}\n#define MODE_FILE {}\n#define MODE_DEVIATION {}\n\
         #define ISOLATED_AWAY {}u\n",
        Class::Noise.slot(),
        tankseg_core::HullSurface::ALL.len(),
        ColourMode::Height as i32,
        ColourMode::File as i32,
        ColourMode::Deviation as i32,
        crate::scene::ISOLATED_AWAY,
    )
}

const VERTEX: &str = r#"
uniform mat4 view_projection;
uniform float point_size;
uniform uint hidden_mask;
uniform vec3 palette[SLOTS];
// ColourMode: segment colours, height, the file's own colours (intensity or RGB), deviation from
// the plate.
uniform int colour_mode;
uniform vec2 height_range;
// Deviation coloured full blue (away from the tank) or red (into it) at this many metres.
uniform float deviation_scale;
uniform vec3 eye;
// Cutaway: hull plate k (label k + 1) is hidden while the eye is outside its plane (normal inward).
uniform vec4 hull_planes[HULL_PLATES];
uniform bool cutaway;
in vec3 position;
in uint label;
#ifdef FILE_COLOURS
// Bound only in this variant: an integer attribute left unbound would fail every draw in WebGL2.
in uvec4 file_rgb;
#endif
#ifdef DEVIATION
// Metres; beyond 1e8: the point is on no plate.
in float deviation;
#endif
out vec3 colour;

// A perceptual blue-to-red ramp for height.
vec3 ramp(float t) {
    t = clamp(t, 0.0, 1.0);
    return clamp(vec3(1.5 - abs(4.0 * t - 3.0), 1.5 - abs(4.0 * t - 2.0), 1.5 - abs(4.0 * t - 1.0)), 0.0, 1.0);
}

void main() {
    // Class::slot_of_code: codes up to the last are their own slot, anything else is noise.
    uint slot = label > LAST_CODE ? NOISE_SLOT : label;
    bool cut = cutaway && slot >= 1u && slot <= uint(HULL_PLATES) && dot(hull_planes[slot - 1u].xyz, eye) + hull_planes[slot - 1u].w < 0.0;
    // Not the member shown alone, while one is.
    if (cut || label == ISOLATED_AWAY || ((hidden_mask >> slot) & 1u) == 1u) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        gl_PointSize = 0.0;
        return;
    }
    gl_Position = view_projection * vec4(position, 1.0);
    gl_PointSize = point_size;
    if (colour_mode == MODE_HEIGHT) {
        colour = ramp((position.z - height_range.x) / max(height_range.y - height_range.x, 1e-3));
    } else if (colour_mode == MODE_FILE) {
#ifdef FILE_COLOURS
        colour = vec3(file_rgb.rgb) / 255.0;
#else
        colour = palette[slot];
#endif
#ifdef DEVIATION
    } else if (colour_mode == MODE_DEVIATION) {
        if (abs(deviation) > 1e8) {
            colour = vec3(0.42);
        } else {
            // Diverging: white at zero, blue away from the tank, red into it.
            float t = clamp(deviation / deviation_scale, -1.0, 1.0);
            colour = t < 0.0 ? mix(vec3(0.97), vec3(0.13, 0.36, 0.85), -t) : mix(vec3(0.97), vec3(0.84, 0.12, 0.12), t);
        }
#endif
    } else {
        colour = palette[slot];
    }
}
"#;

/// Flat colours (no lighting: the palette's bytes reach the screen unchanged).
const FLAT_FRAGMENT: &str = r#"
in vec3 colour;
layout (location = 0) out vec4 out_colour;
void main() {
    out_colour = vec4(colour, 1.0);
}
"#;

pub struct PointsLayer {
    context: Context,
    program: Program,
    /// The same shader reading the file's own colours (mode 2), and the deviations (mode 3).
    file_program: Program,
    deviation_program: Program,
    positions: VertexBuffer<[f32; 3]>,
    labels: VertexBuffer<u8>,
    file_colours: VertexBuffer<[u8; 4]>,
    deviation: VertexBuffer<f32>,
    change: VertexBuffer<f32>,
    /// Point indices (input order) on the GPU, in their GPU order (shuffled).
    shown: Vec<u32>,
    total: usize,
    lod: Option<Lod>,
    /// The eye of the level of detail's last selection.
    selected_from: Option<Eye>,
    file_rgb: Option<Vec<u8>>,
    /// Points the GPU holds at most.
    pub budget: u32,
    palette: [three_d::Vec3; SLOTS],
    pub hidden_mask: u32,
    pub colour_mode: ColourMode,
    /// Deviation shown full blue or red, m.
    pub deviation_scale_m: f32,
    pub point_size_px: f32,
    /// Hull planes (local coordinates, normals toward the tank's inside), labels 1–7; none: no cutaway.
    pub hull_planes: Option<[three_d::Vec4; 7]>,
    pub cutaway: bool,
}

impl PointsLayer {
    pub fn new(context: &Context) -> Result<PointsLayer, String> {
        let compile = |source: &str| {
            Program::from_source(context, source, FLAT_FRAGMENT)
                .map_err(|e| format!("the point shader did not compile: {e}"))
        };
        let constants = shader_constants();
        let program = compile(&format!("{constants}{VERTEX}"))?;
        let file_program = compile(&format!("{constants}#define FILE_COLOURS\n{VERTEX}"))?;
        let deviation_program = compile(&format!("{constants}#define DEVIATION\n{VERTEX}"))?;
        Ok(PointsLayer {
            context: context.clone(),
            program,
            file_program,
            deviation_program,
            positions: VertexBuffer::new(context),
            labels: VertexBuffer::new(context),
            file_colours: VertexBuffer::new(context),
            deviation: VertexBuffer::new(context),
            change: VertexBuffer::new(context),
            shown: Vec::new(),
            total: 0,
            lod: None,
            selected_from: None,
            file_rgb: None,
            budget: crate::DEFAULT_POINT_BUDGET,
            palette: Class::ALL.map(|c| {
                let [r, g, b] = c.colour().map(|v| v as f32 / 255.0);
                three_d::vec3(r, g, b)
            }),
            hidden_mask: 0,
            colour_mode: ColourMode::Segment,
            deviation_scale_m: 0.03,
            point_size_px: 2.0,
            hull_planes: None,
            cutaway: true,
        })
    }

    /// The cloud's points (what the view may draw).
    pub fn total(&self) -> usize {
        self.total
    }

    /// The points on the GPU: all of them, or the level of detail's last selection.
    pub fn drawn(&self) -> usize {
        self.shown.len()
    }

    /// Whether the cloud is over the budget, drawn through its level of detail.
    pub fn has_lod(&self) -> bool {
        self.lod.is_some()
    }

    /// A new budget, the cloud (if any) uploaded again under it (the file's colours kept).
    pub fn set_budget(&mut self, points: u32, cloud: Option<Cloud>) {
        self.budget = points.max(1);
        if let Some(cloud) = cloud {
            let rgb = self.file_rgb.take();
            self.upload(cloud);
            if let Some(rgb) = rgb {
                self.upload_file_colours(rgb);
            }
        }
    }

    /// Takes a new cloud: within the budget it goes to the GPU whole, in a shuffled order (a
    /// fixed permutation: any prefix is an even sample); over it, its level of detail is built
    /// and [`PointsLayer::refresh`] uploads a selection.
    pub fn upload(&mut self, cloud: Cloud) {
        self.total = cloud.labels.len();
        self.file_rgb = None;
        self.selected_from = None;
        if self.total <= self.budget as usize {
            self.lod = None;
            self.shown = crate::order::shuffled(self.total);
            self.fill(cloud);
        } else {
            self.lod = Some(Lod::new(cloud.positions));
            self.shown.clear();
        }
    }

    /// Over the budget, selects the points to draw from `eye` (where it moved since the last
    /// selection) and uploads them.
    pub fn refresh(&mut self, eye: Eye, cloud: Cloud) {
        let Some(lod) = &self.lod else { return };
        if self.selected_from == Some(eye) {
            return;
        }
        self.shown = lod.select(&eye, self.budget as usize);
        self.selected_from = Some(eye);
        self.fill(cloud);
    }

    /// Uploads the shown points' positions, labels, deviations and file colours.
    fn fill(&mut self, cloud: Cloud) {
        let shown = &self.shown;
        let p: Vec<[f32; 3]> = shown
            .iter()
            .map(|&i| {
                let i = i as usize * 3;
                [
                    cloud.positions[i],
                    cloud.positions[i + 1],
                    cloud.positions[i + 2],
                ]
            })
            .collect();
        self.positions.fill(&p);
        drop(p);
        let l: Vec<u8> = shown.iter().map(|&i| cloud.labels[i as usize]).collect();
        self.labels.fill(&l);
        drop(l);
        self.deviation = self.values(cloud.deviation);
        self.change = self.values(cloud.change);
        self.fill_file_colours();
    }

    /// The shown points' values of a per-point map (an empty buffer for none). NaN reaching a
    /// shader is not reliably seen as NaN: points without a value get a sentinel.
    fn values(&self, map: Option<&[f32]>) -> VertexBuffer<f32> {
        let mut buffer = VertexBuffer::new(&self.context);
        if let Some(map) = map {
            let d: Vec<f32> = (self.shown.iter())
                .map(|&i| {
                    Some(map[i as usize])
                        .filter(|v| v.is_finite())
                        .unwrap_or(f32::MAX)
                })
                .collect();
            buffer.fill(&d);
        }
        buffer
    }

    /// The same points' values again (a change map given since they were chosen).
    pub fn refill(&mut self, cloud: Cloud) {
        self.fill(cloud);
    }

    /// New labels for the same cloud (a member isolated or shown with the rest again).
    pub fn refill_labels(&mut self, labels: &[u8]) {
        let l: Vec<u8> = self.shown.iter().map(|&i| labels[i as usize]).collect();
        self.labels.fill(&l);
    }

    /// The file's own colours, RGB per point in input order (kept, to go with every selection).
    pub fn upload_file_colours(&mut self, rgb: Vec<u8>) {
        self.file_rgb = Some(rgb);
        self.fill_file_colours();
    }

    fn fill_file_colours(&mut self) {
        self.file_colours = VertexBuffer::new(&self.context);
        let Some(rgb) = &self.file_rgb else { return };
        let c: Vec<[u8; 4]> = self
            .shown
            .iter()
            .map(|&i| {
                let i = i as usize * 3;
                [rgb[i], rgb[i + 1], rgb[i + 2], 255]
            })
            .collect();
        self.file_colours.fill(&c);
    }

    pub fn draw(&self, camera: &Camera, z_lo: f32, z_hi: f32, budget: Option<u32>) {
        let shown = self.shown.len() as u32;
        if shown == 0 {
            return;
        }
        let count = budget.map_or(shown, |b| b.min(shown));
        let file_colours =
            self.colour_mode == ColourMode::File && self.file_colours.vertex_count() == shown;
        // The change is drawn as a deviation is, from its own buffer.
        let values = match self.colour_mode {
            ColourMode::Deviation => Some(&self.deviation),
            ColourMode::Change => Some(&self.change),
            _ => None,
        }
        .filter(|b| b.vertex_count() == shown);
        let deviation = values.is_some();
        let p = if file_colours {
            &self.file_program
        } else if deviation {
            &self.deviation_program
        } else {
            &self.program
        };
        p.use_uniform("view_projection", camera.projection() * camera.view());
        p.use_uniform("point_size", self.point_size_px);
        p.use_uniform("hidden_mask", self.hidden_mask);
        p.use_uniform_array("palette", &self.palette);
        let mode = match self.colour_mode {
            ColourMode::File if !file_colours => ColourMode::Segment,
            ColourMode::Deviation | ColourMode::Change if !deviation => ColourMode::Segment,
            ColourMode::Change => ColourMode::Deviation,
            m => m,
        };
        p.use_uniform("colour_mode", mode as i32);
        p.use_uniform("height_range", three_d::vec2(z_lo, z_hi));
        if deviation {
            p.use_uniform("deviation_scale", self.deviation_scale_m.max(1e-4));
        }
        p.use_uniform("eye", camera.position());
        let planes = self
            .hull_planes
            .unwrap_or([three_d::vec4(0.0, 0.0, 0.0, 1.0); 7]);
        p.use_uniform_array("hull_planes", &planes);
        p.use_uniform(
            "cutaway",
            if self.cutaway && self.hull_planes.is_some() {
                1i32
            } else {
                0
            },
        );
        p.use_vertex_attribute("position", &self.positions);
        p.use_vertex_attribute("label", &self.labels);
        if file_colours {
            p.use_vertex_attribute("file_rgb", &self.file_colours);
        }
        if let Some(values) = values {
            p.use_vertex_attribute("deviation", values);
        }
        let states = RenderStates {
            depth_test: DepthTest::Less,
            ..Default::default()
        };
        p.draw_with(states, camera.viewport(), || {
            use three_d::context::HasContext;
            // SAFETY: the program is bound with every attribute the shader reads, each buffer
            // holding `shown` vertices, and `count` is at most that: the draw reads no
            // vertex beyond the buffers.
            #[allow(unsafe_code)]
            unsafe {
                self.context
                    .draw_arrays(three_d::context::POINTS, 0, count as i32);
            }
        });
    }
}
