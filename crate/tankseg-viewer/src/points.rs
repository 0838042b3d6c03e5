//! The cloud as GL points: one vertex per point (position, label), coloured in the shader from the
//! class palette, by height, by the file's colours or by the deviation from the plate; hidden
//! classes are moved out of the clip volume. The cutaway hides
//! each hull plate while the camera is outside it, so the inside of the tank is seen from anywhere.

use crate::ColourMode;
use tankseg_core::Class;
use three_d::{Camera, Context, DepthTest, Program, RenderStates, VertexBuffer};

/// Class slots ([`Class::slot`]): labels 0–10, then 11 for noise.
const SLOTS: usize = Class::ALL.len();

const VERTEX: &str = r#"
uniform mat4 view_projection;
uniform float point_size;
uniform uint hidden_mask;
uniform vec3 palette[12];
// ColourMode: 0 segment colours, 1 height, 2 the file's own colours (intensity or RGB),
// 3 deviation from the plate.
uniform int colour_mode;
uniform vec2 height_range;
// Deviation coloured full blue (away from the tank) or red (into it) at this many metres.
uniform float deviation_scale;
uniform vec3 eye;
// Cutaway: hull plate k (label k + 1) is hidden while the eye is outside its plane (normal inward).
uniform vec4 hull_planes[7];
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
    // Class::slot_of_code: codes 0–10 are their own slot, anything else is noise.
    uint slot = label > 10u ? 11u : label;
    bool cut = cutaway && slot >= 1u && slot <= 7u && dot(hull_planes[slot - 1u].xyz, eye) + hull_planes[slot - 1u].w < 0.0;
    if (cut || ((hidden_mask >> slot) & 1u) == 1u) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        gl_PointSize = 0.0;
        return;
    }
    gl_Position = view_projection * vec4(position, 1.0);
    gl_PointSize = point_size;
    if (colour_mode == 1) {
        colour = ramp((position.z - height_range.x) / max(height_range.y - height_range.x, 1e-3));
    } else if (colour_mode == 2) {
#ifdef FILE_COLOURS
        colour = vec3(file_rgb.rgb) / 255.0;
#else
        colour = palette[slot];
#endif
#ifdef DEVIATION
    } else if (colour_mode == 3) {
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
    count: u32,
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
        let program = compile(VERTEX)?;
        let file_program = compile(&format!("#define FILE_COLOURS\n{VERTEX}"))?;
        let deviation_program = compile(&format!("#define DEVIATION\n{VERTEX}"))?;
        Ok(PointsLayer {
            context: context.clone(),
            program,
            file_program,
            deviation_program,
            positions: VertexBuffer::new(context),
            labels: VertexBuffer::new(context),
            file_colours: VertexBuffer::new(context),
            deviation: VertexBuffer::new(context),
            count: 0,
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

    pub fn count(&self) -> usize {
        self.count as usize
    }

    /// Uploads the points in a shuffled order (a fixed permutation): any prefix is an even sample.
    pub fn upload(&mut self, positions: &[f32], labels: &[u8]) {
        let order = crate::order::shuffled(labels.len());
        let p: Vec<[f32; 3]> = order
            .iter()
            .map(|&i| {
                let i = i as usize * 3;
                [positions[i], positions[i + 1], positions[i + 2]]
            })
            .collect();
        self.positions.fill(&p);
        drop(p);
        let l: Vec<u8> = order.iter().map(|&i| labels[i as usize]).collect();
        self.labels.fill(&l);
        self.count = labels.len() as u32;
        self.file_colours = VertexBuffer::new(&self.context);
        self.deviation = VertexBuffer::new(&self.context);
    }

    /// The points' deviations, m per point in input order (NaN off plates), uploaded in the
    /// points' order.
    pub fn upload_deviation(&mut self, deviation: &[f32]) {
        let order = crate::order::shuffled(self.count as usize);
        // NaN reaching a shader is not reliably seen as NaN: off-plate points get a sentinel.
        let d: Vec<f32> = order
            .iter()
            .map(|&i| {
                let v = deviation[i as usize];
                if v.is_finite() {
                    v
                } else {
                    f32::MAX
                }
            })
            .collect();
        self.deviation.fill(&d);
    }

    /// The file's own colours, RGB per point in input order (uploaded in the points' order).
    pub fn upload_file_colours(&mut self, rgb: &[u8]) {
        let order = crate::order::shuffled(self.count as usize);
        let c: Vec<[u8; 4]> = order
            .iter()
            .map(|&i| {
                let i = i as usize * 3;
                [rgb[i], rgb[i + 1], rgb[i + 2], 255]
            })
            .collect();
        self.file_colours.fill(&c);
    }

    pub fn draw(&self, camera: &Camera, z_lo: f32, z_hi: f32, budget: Option<u32>) {
        if self.count == 0 {
            return;
        }
        let count = budget.map_or(self.count, |b| b.min(self.count));
        let file_colours =
            self.colour_mode == ColourMode::File && self.file_colours.vertex_count() == self.count;
        let deviation = self.colour_mode == ColourMode::Deviation
            && self.deviation.vertex_count() == self.count;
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
            ColourMode::Deviation if !deviation => ColourMode::Segment,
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
        if deviation {
            p.use_vertex_attribute("deviation", &self.deviation);
        }
        let states = RenderStates {
            depth_test: DepthTest::Less,
            ..Default::default()
        };
        p.draw_with(states, camera.viewport(), || {
            use three_d::context::HasContext;
            // SAFETY: the program is bound with every attribute the shader reads, each buffer
            // holding `self.count` vertices, and `count` is at most that: the draw reads no
            // vertex beyond the buffers.
            #[allow(unsafe_code)]
            unsafe {
                self.context
                    .draw_arrays(three_d::context::POINTS, 0, count as i32);
            }
        });
    }
}

/// The bounding box of x, y, z triples.
pub fn bounds(positions: &[f32]) -> (glam::Vec3, glam::Vec3) {
    let mut lo = glam::Vec3::splat(f32::MAX);
    let mut hi = glam::Vec3::splat(f32::MIN);
    for p in positions.chunks_exact(3) {
        let v = glam::Vec3::from_slice(p);
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo.x > hi.x {
        (glam::Vec3::ZERO, glam::Vec3::ONE)
    } else {
        (lo, hi)
    }
}
