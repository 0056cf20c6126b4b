//! Sphere-triangle geometry: the closest point of a triangle to a point, classified by the
//! feature it lies on (the face, one of the three edges, one of the three vertices).

use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// The feature of a triangle the closest point lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Feature {
    /// The interior of the face.
    Face,
    /// Edge `k`: 0 = (a, b), 1 = (b, c), 2 = (c, a).
    Edge(u8),
    /// Vertex `k`: 0 = a, 1 = b, 2 = c.
    Vertex(u8),
}

impl Feature {
    /// Sort rank: faces before edges before vertices.
    #[inline]
    pub fn rank(self) -> u8 {
        match self {
            Feature::Face => 0,
            Feature::Edge(_) => 1,
            Feature::Vertex(_) => 2,
        }
    }
}

/// A triangle with the data the contact search needs precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// First vertex [m].
    pub a: V3,
    /// Edge b - a [m].
    pub ab: V3,
    /// Edge c - a [m].
    pub ac: V3,
    /// Unit normal `ab x ac / |ab x ac|` (right-handed in the vertex order).
    pub normal: V3,
}

impl Triangle {
    /// The triangle (a, b, c); `None` when degenerate (zero area or non-finite).
    pub fn new(a: V3, b: V3, c: V3) -> Option<Self> {
        let ab = b - a;
        let ac = c - a;
        let cr = ab.cross(&ac);
        let area2 = cr.norm();
        let scale = ab
            .norm_squared()
            .max(ac.norm_squared())
            .max((c - b).norm_squared());
        // zero (or round-off) area relative to the longest edge
        if !(area2.is_finite() && area2 > 1e-12 * scale) {
            return None;
        }
        Some(Self {
            a,
            ab,
            ac,
            normal: cr / area2,
        })
    }

    /// The closest point of the triangle to `p` and the feature it lies on (Ericson,
    /// *Real-Time Collision Detection*, sec. 5.1.5: Voronoi regions of the vertices, then of
    /// the edges, else the face).
    #[inline]
    pub fn closest_point(&self, p: V3) -> (V3, Feature) {
        let (a, ab, ac) = (self.a, self.ab, self.ac);
        let ap = p - a;
        let d1 = ab.dot(&ap);
        let d2 = ac.dot(&ap);
        if d1 <= 0.0 && d2 <= 0.0 {
            return (a, Feature::Vertex(0));
        }
        let bp = ap - ab;
        let d3 = ab.dot(&bp);
        let d4 = ac.dot(&bp);
        if d3 >= 0.0 && d4 <= d3 {
            return (a + ab, Feature::Vertex(1));
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            let v = d1 / (d1 - d3);
            return (a + ab * v, Feature::Edge(0));
        }
        let cp = ap - ac;
        let d5 = ab.dot(&cp);
        let d6 = ac.dot(&cp);
        if d6 >= 0.0 && d5 <= d6 {
            return (a + ac, Feature::Vertex(2));
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            let w = d2 / (d2 - d6);
            return (a + ac * w, Feature::Edge(2));
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            let b = a + ab;
            return (b + (ac - ab) * w, Feature::Edge(1));
        }
        // inside the face: the projection onto the plane
        (p - self.normal * self.normal.dot(&ap), Feature::Face)
    }

    /// Axis-aligned bounding box (lower, upper corner).
    pub fn aabb(&self) -> (V3, V3) {
        let (b, c) = (self.a + self.ab, self.a + self.ac);
        (self.a.inf(&b).inf(&c), self.a.sup(&b).sup(&c))
    }
}

/// A sphere-triangle contact found in the mesh's reference frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// Triangle index.
    pub tri: u32,
    /// Feature of the closest point.
    pub feature: Feature,
    /// Closest point on the triangle [m].
    pub point: V3,
    /// Unit normal from the triangle to the sphere centre.
    pub normal: V3,
    /// Distance of the sphere centre from the triangle [m] (below the radius).
    pub dist: f64,
}

/// The contact of a sphere (centre `x`, radius `r`) with triangle `tri`, if it overlaps.
///
/// Contacts are two-sided. On the face the normal is the triangle's own normal (with the
/// sign of the side the centre is on) and the distance the height above its plane, so a
/// triangulated plane gives exactly the plane-wall geometry; on an edge or a vertex the
/// normal points from the closest point to the centre. A centre exactly on an edge or
/// vertex (distance 0, no normal) is not a contact.
#[inline]
pub fn touch(t: &Triangle, tri: u32, x: V3, r: f64) -> Option<Touch> {
    let (point, feature) = t.closest_point(x);
    let (normal, dist) = if feature == Feature::Face {
        let h = (x - t.a).dot(&t.normal);
        if h >= 0.0 {
            (t.normal, h)
        } else {
            (-t.normal, -h)
        }
    } else {
        let d = x - point;
        let dist = d.norm();
        if dist == 0.0 {
            return None;
        }
        (d / dist, dist)
    };
    (dist < r).then_some(Touch {
        tri,
        feature,
        point,
        normal,
        dist,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Triangle {
        Triangle::new(
            V3::new(0.0, 0.0, 0.0),
            V3::new(1.0, 0.0, 0.0),
            V3::new(0.0, 1.0, 0.0),
        )
        .unwrap()
    }

    #[test]
    fn regions() {
        let t = tri();
        let cases = [
            (
                V3::new(0.2, 0.2, 0.5),
                Feature::Face,
                V3::new(0.2, 0.2, 0.0),
            ),
            (V3::new(-1.0, -1.0, 0.3), Feature::Vertex(0), V3::zeros()),
            (
                V3::new(2.0, -0.1, 0.0),
                Feature::Vertex(1),
                V3::new(1.0, 0.0, 0.0),
            ),
            (
                V3::new(-0.1, 2.0, 0.0),
                Feature::Vertex(2),
                V3::new(0.0, 1.0, 0.0),
            ),
            (
                V3::new(0.5, -1.0, 1.0),
                Feature::Edge(0),
                V3::new(0.5, 0.0, 0.0),
            ),
            (
                V3::new(1.0, 1.0, 0.0),
                Feature::Edge(1),
                V3::new(0.5, 0.5, 0.0),
            ),
            (
                V3::new(-1.0, 0.25, 0.0),
                Feature::Edge(2),
                V3::new(0.0, 0.25, 0.0),
            ),
        ];
        for (p, f, q) in cases {
            let (c, g) = t.closest_point(p);
            assert_eq!(g, f, "{p:?}");
            assert!((c - q).norm() < 1e-15, "{p:?}: {c:?} vs {q:?}");
        }
    }

    #[test]
    fn touch_two_sided_and_degenerate() {
        let t = tri();
        let a = touch(&t, 0, V3::new(0.2, 0.2, -0.3), 0.5).unwrap();
        assert_eq!(a.normal, V3::new(0.0, 0.0, -1.0));
        assert!((a.dist - 0.3).abs() < 1e-15);
        assert!(touch(&t, 0, V3::new(0.2, 0.2, 0.6), 0.5).is_none());
        assert!(
            Triangle::new(V3::zeros(), V3::new(1.0, 0.0, 0.0), V3::new(2.0, 0.0, 0.0)).is_none()
        );
    }
}
