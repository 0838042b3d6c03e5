//! Overlay lines (spacing dimensions, plate outlines): drawn over the cloud, never hidden by it,
//! blended by their alpha (dimensions fade out when seen end-on).

use crate::scene::Lines;
use three_d::{Blend, Camera, Context, DepthTest, Program, RenderStates, VertexBuffer, WriteMask};

const VERTEX: &str = r#"
uniform mat4 view_projection;
in vec3 position;
in vec4 rgba;
out vec4 colour;
void main() {
    gl_Position = view_projection * vec4(position, 1.0);
    colour = rgba;
}
"#;

const FRAGMENT: &str = r#"
in vec4 colour;
layout (location = 0) out vec4 out_colour;
void main() {
    out_colour = colour;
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
    pub fn new(context: &Context) -> Result<LinesLayer, String> {
        let program = Program::from_source(context, VERTEX, FRAGMENT)
            .map_err(|e| format!("the line shader did not compile: {e}"))?;
        Ok(LinesLayer {
            context: context.clone(),
            program,
            positions: VertexBuffer::new(context),
            colours: VertexBuffer::new(context),
            count: 0,
        })
    }

    pub fn upload(&mut self, lines: &Lines) {
        let p: Vec<[f32; 3]> = lines
            .segments
            .iter()
            .flat_map(|s| s.map(|v| v.to_array()))
            .collect();
        let c: Vec<[f32; 4]> = lines.colours.iter().flat_map(|&c| [c, c]).collect();
        self.positions.fill(&p);
        self.colours.fill(&c);
        self.count = p.len() as u32;
    }

    pub fn draw(&self, camera: &Camera) {
        if self.count == 0 {
            return;
        }
        let p = &self.program;
        p.use_uniform("view_projection", camera.projection() * camera.view());
        p.use_vertex_attribute("position", &self.positions);
        p.use_vertex_attribute("rgba", &self.colours);
        let states = RenderStates {
            depth_test: DepthTest::Always,
            write_mask: WriteMask::COLOR,
            blend: Blend::TRANSPARENCY,
            ..Default::default()
        };
        p.draw_with(states, camera.viewport(), || {
            use three_d::context::HasContext;
            // SAFETY: both attributes are bound to buffers of `self.count` vertices, as uploaded
            // together: the draw reads no vertex beyond them.
            #[allow(unsafe_code)]
            unsafe {
                self.context
                    .draw_arrays(three_d::context::LINES, 0, self.count as i32);
            }
        });
    }
}
