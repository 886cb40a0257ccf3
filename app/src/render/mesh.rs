//! The unit meshes every solid is an instance of: the cube [-1, 1]^3 with flat faces, and a
//! cylinder along z of radius 1 and half height 1 with flat caps.

use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// Segments around a cylinder: enough that a wheel or rotor reads as round in a 640 px image.
pub const CYLINDER_SEGMENTS: u32 = 24;

#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u16>,
}

impl MeshData {
    fn quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3]) {
        let base = self.vertices.len() as u16;
        for position in corners {
            self.vertices.push(Vertex { position, normal });
        }
        self.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
}

/// Six faces, four vertices each, wound counter-clockwise seen from outside.
pub fn cube() -> MeshData {
    let mut m = MeshData::default();
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut normal = [0.0; 3];
            normal[axis] = sign;
            let corner = |a: f32, b: f32| {
                let mut p = [0.0; 3];
                p[axis] = sign;
                p[u] = a;
                p[v] = b;
                p
            };
            let face = if sign > 0.0 {
                [
                    corner(-1.0, -1.0),
                    corner(1.0, -1.0),
                    corner(1.0, 1.0),
                    corner(-1.0, 1.0),
                ]
            } else {
                [
                    corner(-1.0, -1.0),
                    corner(-1.0, 1.0),
                    corner(1.0, 1.0),
                    corner(1.0, -1.0),
                ]
            };
            m.quad(face, normal);
        }
    }
    m
}

/// Side quads with smooth normals and two flat caps.
pub fn cylinder() -> MeshData {
    let mut m = MeshData::default();
    let n = CYLINDER_SEGMENTS;
    let at = |k: u32| {
        let a = k as f32 / n as f32 * std::f32::consts::TAU;
        (a.cos(), a.sin())
    };
    for k in 0..n {
        let ((c0, s0), (c1, s1)) = (at(k), at(k + 1));
        let base = m.vertices.len() as u16;
        for (c, s, z) in [(c0, s0, -1.0), (c1, s1, -1.0), (c1, s1, 1.0), (c0, s0, 1.0)] {
            m.vertices.push(Vertex {
                position: [c, s, z],
                normal: [c, s, 0.0],
            });
        }
        m.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    for z in [1.0f32, -1.0] {
        let centre = m.vertices.len() as u16;
        m.vertices.push(Vertex {
            position: [0.0, 0.0, z],
            normal: [0.0, 0.0, z],
        });
        for k in 0..=n {
            let (c, s) = at(k);
            m.vertices.push(Vertex {
                position: [c, s, z],
                normal: [0.0, 0.0, z],
            });
        }
        for k in 0..n as u16 {
            let (a, b) = (centre + 1 + k, centre + 2 + k);
            if z > 0.0 {
                m.indices.extend_from_slice(&[centre, a, b]);
            } else {
                m.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_winding(m: &MeshData) {
        for t in m.indices.chunks(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| glam::Vec3::from(m.vertices[i as usize].position));
            let face_normal = (b - a).cross(c - a);
            let n = glam::Vec3::from(m.vertices[t[0] as usize].normal);
            assert!(face_normal.dot(n) > 0.0, "triangle {t:?} faces inwards");
        }
    }

    #[test]
    fn cube_faces_point_outwards() {
        let m = cube();
        assert_eq!((m.vertices.len(), m.indices.len()), (24, 36));
        check_winding(&m);
    }

    #[test]
    fn cylinder_faces_point_outwards() {
        let m = cylinder();
        check_winding(&m);
        assert!(m.vertices.len() < u16::MAX as usize);
    }
}
