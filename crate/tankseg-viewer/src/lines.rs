//! Overlay lines (spacing dimensions, plate outlines): drawn over the cloud, never hidden by it.

use three_d::{Camera, Context, DepthTest, Program, RenderStates, VertexBuffer, WriteMask};
use wasm_bindgen::JsError;

const VERTEX: &str = r#"
uniform mat4 view_projection;
in vec3 position;
in vec4 rgb;
out vec3 colour;
void main() {
    gl_Position = view_projection * vec4(position, 1.0);
    colour = rgb.rgb;
}
"#;

pub struct LinesLayer {
    context: Context,
    program: Program,
    positions: VertexBuffer<[f32; 3]>,
    colours: VertexBuffer<[f32; 4]>,
    count: u32,
}

impl LinesLayer {
    pub fn new(context: &Context) -> Result<LinesLayer, JsError> {
        let program = Program::from_source(context, VERTEX, crate::points::FLAT_FRAGMENT)
            .map_err(|e| JsError::new(&format!("the line shader did not compile: {e}")))?;
        Ok(LinesLayer {
            context: context.clone(),
            program,
            positions: VertexBuffer::new(context),
            colours: VertexBuffer::new(context),
            count: 0,
        })
    }

    /// `segments`: 6 floats per line (two points); `colours`: 3 bytes per line.
    pub fn upload(&mut self, segments: &[f32], colours: &[u8]) {
        let lines = (segments.len() / 6).min(colours.len() / 3);
        let p: Vec<[f32; 3]> = segments[..lines * 6]
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let c: Vec<[f32; 4]> = colours[..lines * 3]
            .chunks_exact(3)
            .flat_map(|c| {
                let v = [
                    c[0] as f32 / 255.0,
                    c[1] as f32 / 255.0,
                    c[2] as f32 / 255.0,
                    1.0,
                ];
                [v, v]
            })
            .collect();
        self.positions.fill(&p);
        self.colours.fill(&c);
        self.count = (lines * 2) as u32;
    }

    pub fn draw(&self, camera: &Camera) {
        if self.count == 0 {
            return;
        }
        let p = &self.program;
        p.use_uniform("view_projection", camera.projection() * camera.view());
        p.use_vertex_attribute("position", &self.positions);
        p.use_vertex_attribute("rgb", &self.colours);
        let states = RenderStates {
            depth_test: DepthTest::Always,
            write_mask: WriteMask::COLOR,
            ..Default::default()
        };
        p.draw_with(states, camera.viewport(), || unsafe {
            use three_d::context::HasContext;
            self.context
                .draw_arrays(three_d::context::LINES, 0, self.count as i32);
        });
    }
}
