//! Counts of the work a render did, summed over tiles.

use std::ops::AddAssign;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub primary_rays: u64,
    pub reflection_rays: u64,
    pub refraction_rays: u64,
    pub shadow_rays: u64,
    /// Secondary rays not traced because adaptive depth control or the
    /// depth limit stopped them.
    pub depth_culled: u64,
    /// Lights not tested with a shadow ray because they could add less
    /// than the adaptive depth threshold.
    pub shadows_culled: u64,
    /// Lights skipped at a surface point before any shadow ray: the point
    /// faces away from the light, or lies outside a spot light's cone.
    pub lights_behind: u64,
    pub lights_outside_cone: u64,
    /// Fill lights' contributions, which take no shadow ray.
    pub fill_unshadowed: u64,
    /// Shadow rays that left a convex primitive on the outside of its
    /// surface and so did not test it.
    pub convex_skipped: u64,
    /// Shadow rays that tested the objects of their light buffer cell
    /// rather than walking the hierarchy.
    pub light_buffered: u64,
    /// Primary rays that tested the objects of their camera buffer cell
    /// rather than walking the hierarchy.
    pub camera_buffered: u64,
    /// Bounding boxes tested by the hierarchy's traversals, the ones the
    /// ray missed (whose subtrees were never looked at), and the objects
    /// the traversals handed on to be intersected.
    pub boxes_tested: u64,
    pub boxes_missed: u64,
    pub objects_tested: u64,
    /// Pixels the adaptive supersampling subdivided.
    pub refined_pixels: u64,
    /// Samples whose value was not finite and was replaced by zero.
    pub non_finite_samples: u64,
    /// Samples brighter than float32 can hold, saturated at its maximum.
    pub saturated_samples: u64,
    /// Pixels the distributed sampler estimated, and of them those that met
    /// the adaptive target before the most rays.
    pub distributed_pixels: u64,
    pub stopped_early: u64,
    /// Points drawn on sized lights, and rays drawn from glossy lobes
    /// (these also count as reflection or refraction rays when traced).
    pub light_samples: u64,
    pub lobe_samples: u64,
}

impl AddAssign for Counters {
    fn add_assign(&mut self, other: Self) {
        self.primary_rays += other.primary_rays;
        self.reflection_rays += other.reflection_rays;
        self.refraction_rays += other.refraction_rays;
        self.shadow_rays += other.shadow_rays;
        self.depth_culled += other.depth_culled;
        self.refined_pixels += other.refined_pixels;
        self.shadows_culled += other.shadows_culled;
        self.lights_behind += other.lights_behind;
        self.lights_outside_cone += other.lights_outside_cone;
        self.fill_unshadowed += other.fill_unshadowed;
        self.convex_skipped += other.convex_skipped;
        self.light_buffered += other.light_buffered;
        self.camera_buffered += other.camera_buffered;
        self.boxes_tested += other.boxes_tested;
        self.boxes_missed += other.boxes_missed;
        self.objects_tested += other.objects_tested;
        self.non_finite_samples += other.non_finite_samples;
        self.saturated_samples += other.saturated_samples;
        self.distributed_pixels += other.distributed_pixels;
        self.stopped_early += other.stopped_early;
        self.light_samples += other.light_samples;
        self.lobe_samples += other.lobe_samples;
    }
}
