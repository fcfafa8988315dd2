//! The catalogue of named GHD variants of `pursuit eval detect` (evaluation.md): the
//! faithful pipeline `ghd` (vision.md §2) and the improved `ghd-cut...` family, each the
//! previous one plus the step its doc comment says, so `pursuit eval detect` shows what
//! every step adds. The station's detectors are [`GhdConfig::cut_cnn`] (photo) and the
//! live-frame setting built from it in the station's config.

use super::blobs::BlobConfig;
use super::body::BodyConfig;
use super::cases::PairTable;
use super::cut::{CutConfig, CutModels, MinExtent};
use super::face::FaceConfig;
use super::figure::FigureConfig;
use super::mtcnn::MtcnnConfig;
use super::template::Placement;
use super::GhdConfig;

impl GhdConfig {
    /// The pipeline exactly as vision.md §2 specifies it (the reference, `ghd`). It finds
    /// people but places the upper body poorly on street photos, which is why the `ghd-cut`
    /// family exists (`pursuit eval detect` compares them).
    pub fn faithful() -> Self {
        Self {
            name: "ghd".into(),
            working_long_side: 640,
            min_probability: 0.3,
            max_candidates: 8,
            hypothesis_floor: 1e-4,
            blobs: BlobConfig::default(),
            face: FaceConfig::default(),
            pairs: PairTable::default(),
            body: BodyConfig::default(),
            figure: FigureConfig::default(),
            cut: None,
            prefer_faces: false,
            largest_face_first: None,
        }
    }

    /// `ghd-cut`: the faithful person plus the upper body segmented by graph
    /// cut from body-proportion seeds ([`super::cut`]), a coarse whole-image face
    /// pass ([`FaceConfig::whole_image_min_share`]) and faces first
    /// ([`GhdConfig::prefer_faces`]).
    ///
    /// Each part is needed: the cut alone anchors on the wrong person on
    /// many photos; the face pass and faces first fix the anchor; the
    /// mid-thigh band ([`CutConfig::legs_from`]) keeps trousers out of the
    /// upper body. Superseded by [`GhdConfig::cut_faces`] and the later
    /// variants; kept so `pursuit eval detect` shows each step.
    pub fn cut() -> Self {
        Self {
            name: "ghd-cut".into(),
            cut: Some(CutConfig::default()),
            prefer_faces: true,
            face: FaceConfig {
                whole_image_min_share: Some(0.08),
                ..FaceConfig::default()
            },
            ..Self::faithful()
        }
    }

    /// `ghd-cut-faces`: [`GhdConfig::cut`] with a face search that reaches
    /// smaller faces: the coarse whole-image pass from 5 % of the short side
    /// (`ghd-cut`: 8 %), a pyramid step of 1.15 in both passes (1.1) and the
    /// three best head candidates searched (6). Why: on CCP `ghd-cut` found
    /// no face, or only a false one, on 14 of 100 photos and then explained
    /// the person by background blobs (head IoU < 0.1); most of the missed
    /// faces were frontal but just under the 8 % floor. The coarser steps
    /// pay for the larger coarse image (vision.md §2.2: the cascade may run
    /// where it is cheap, tuned for precision).
    pub fn cut_faces() -> Self {
        let cut = Self::cut();
        Self {
            name: "ghd-cut-faces".into(),
            face: FaceConfig {
                whole_image_min_share: Some(0.05),
                coarse_scale_factor: 1.15,
                scale_factor: 1.15,
                max_head_regions: 3,
                ..cut.face
            },
            ..cut
        }
    }

    /// `ghd-cut-skin`: [`GhdConfig::cut_faces`] with plausible faces only
    /// ([`super::plausible`]: skin on the cheeks, [`FaceConfig::min_skin_share`];
    /// room for a chest below the chin, [`FaceConfig::min_room_below`]; no
    /// face on the body of a higher face, [`FaceConfig::one_face_per_body`]),
    /// and the profile cascade when no frontal face remains
    /// ([`FaceConfig::fallback_cascade_file`]). The reported upper body is
    /// at least the body model's ([`MinExtent::body_model`]). The template
    /// is `ghd-cut-faces`' (coverage 0.2, centred at fill 0.9), as the body
    /// model of the depth estimate expects (drone.md §4.0; see
    /// [`GhdConfig::cut_skin_pure`] for why that matters).
    /// Too slow for live frames: with no plausible face the profile pass
    /// scans the whole frame twice (`cargo bench -p pursuit-vision --bench
    /// ghd` times it). Each plausibility check removes false faces that
    /// made GHD build the person on a collar or a column.
    pub fn cut_skin() -> Self {
        let base = Self::cut_faces();
        let cut = base.cut.clone().unwrap_or_default();
        Self {
            name: "ghd-cut-skin".into(),
            cut: Some(CutConfig {
                min_extent: Some(MinExtent::body_model()),
                ..cut
            }),
            face: FaceConfig {
                min_skin_share: Some(0.4),
                min_room_below: Some(1.8),
                fallback_cascade_file: Some("haarcascade_profileface.xml".into()),
                one_face_per_body: true,
                ..base.face.clone()
            },
            ..base
        }
    }

    /// `ghd-cut-skin-pure`: [`GhdConfig::cut_skin`] with the template as the
    /// largest square of nearly pure garment (fill 0.99) whose centre is at
    /// most 2 head units below the chin ([`Placement::Largest`]) and garment
    /// rows and columns kept down to 10 % of the fullest one (sleeves;
    /// coverage 0.2 before), and no skin-coloured pixel in the template
    /// ([`CutConfig::template_avoids_skin`]) — the best variant on CCP, for a
    /// photo whose template must hold clothing only.
    ///
    /// The purer the template, the higher `template_purity_mean`; the fill
    /// of 0.99 and the largest-square placement are what raise it.
    ///
    /// Not for the pursuit loop: the depth estimate takes the target's
    /// height as k × the template side with k clamped to the body model's
    /// [1, 1.25] (drone.md §4.0), so a smaller template reads as a farther
    /// person and the drone closes in too far (`pursuit mission
    /// --ghd-variant ghd-cut-skin-pure --scenario drone/scenarios/sentry.toml`
    /// shows the smaller `min_distance_m` and lower `in_frame_ratio`).
    pub fn cut_skin_pure() -> Self {
        Self::pure("ghd-cut-skin-pure", Self::cut_skin())
    }

    /// `base` with the pure template of [`GhdConfig::cut_skin_pure`].
    fn pure(name: &str, base: Self) -> Self {
        let cut = base.cut.clone().unwrap_or_default();
        Self {
            name: name.into(),
            cut: Some(CutConfig {
                template_fill: 0.99,
                template_placement: Placement::Largest,
                template_max_below_chin: 2.0,
                coverage: 0.1,
                template_avoids_skin: true,
                ..cut
            }),
            ..base
        }
    }

    /// `ghd-cut-cnn`: [`GhdConfig::cut_skin`] with MTCNN's faces over the
    /// whole image ([`FaceConfig::cnn`], [`super::mtcnn`]) in place of the Haar
    /// cascades, and the largest sure face first
    /// ([`GhdConfig::largest_face_first`], 0.99). The skin, room and
    /// one-face-per-body checks are off: on CCP they changed nothing with
    /// MTCNN's faces (with them: the same upper_hit_50 and purity to the
    /// fourth decimal). The reported upper body keeps its wider side within
    /// 1.3 times the narrower about the face's axis
    /// ([`CutConfig::max_side_ratio`]; the template and the box height, which
    /// the acquisition compares, do not change): what the cut joins to one
    /// side of a garment (a handbag, a coat over an arm) is not symmetric,
    /// the garment is. Why MTCNN: the Haar cascade misses faces behind
    /// sunglasses, under a hat brim or turned aside, and GHD then builds the
    /// person on a false face; MTCNN finds them and costs less than the
    /// cascades' whole-image passes (`pursuit eval detect` reports both).
    pub fn cut_cnn() -> Self {
        let base = Self::cut_skin();
        let cut = base.cut.clone().unwrap_or_default();
        Self {
            name: "ghd-cut-cnn".into(),
            cut: Some(CutConfig {
                max_side_ratio: Some(1.3),
                ..cut
            }),
            face: FaceConfig {
                cnn: Some(MtcnnConfig::default()),
                around_heads: false,
                whole_image_min_share: None,
                fallback_cascade_file: None,
                min_skin_share: None,
                min_room_below: None,
                one_face_per_body: false,
                frames_around_heads: true,
                ..base.face.clone()
            },
            largest_face_first: Some(0.99),
            ..base
        }
    }

    /// `ghd-cut-cnn-pure`: [`GhdConfig::cut_cnn`] with the pure template of
    /// [`GhdConfig::cut_skin_pure`]; the best on CCP (see [`GhdConfig::cut_cnn`]).
    pub fn cut_cnn_pure() -> Self {
        Self::pure("ghd-cut-cnn-pure", Self::cut_cnn())
    }

    /// Every named variant the evaluation knows, the faithful one first.
    pub fn variants() -> Vec<GhdConfig> {
        vec![
            Self::faithful(),
            Self::cut(),
            Self::cut_faces(),
            Self::cut_skin(),
            Self::cut_skin_pure(),
            Self::cut_cnn(),
            Self::cut_cnn_pure(),
        ]
    }

    /// `ghd-cut-cnn-frames`, the station's detector on live frames: [`GhdConfig::cut_cnn`]
    /// with MTCNN over the whole frame instead of only around the three best gradient head
    /// candidates ([`FaceConfig::frames_around_heads`] off) and fewer windows for O-Net
    /// ([`MtcnnConfig::frames`]), and the cut's colour models learnt from the seeds alone
    /// ([`CutModels::Seeded`]; the photo's: [`CutModels::Relearnt`], three iterations).
    ///
    /// Why the face search: the head candidates of the blob pairs can all lie on background
    /// texture (in the default simulated world: the backdrop's windows and the lawn), and
    /// then MTCNN never looks at the person's face; without a face the head–shoulder
    /// explanation alone stays far under `min_probability`, so a person in plain view is
    /// never proposed (vision.md §2.2). Over the whole frame the face is found whenever it
    /// is at least MTCNN's 24 px (`face.cnn.min_face`): in the default simulated world a
    /// person up to ≈ 4.5 m away.
    ///
    /// Why the seeded models: the cut of the two most probable people was over half of a
    /// frame's cost. Re-learning the models from the cut's own output did not acquire more
    /// people on the frames (vision.md §4.1 has the measurements), so the frames' cut learns
    /// them once, from the body-proportion seeds, and cuts once, over the rows that may be
    /// garment. The station cuts the photo with its own detector (`pursuit.photo_ghd`,
    /// [`GhdConfig::cut_cnn`]): a photo is cut once.
    ///
    /// Cost: `pursuit eval detect --detectors ghd-cut-cnn-frames --frames DIR` times it on
    /// the frames of `DIR` (`frame_ms_median`, `frame_ms_p90`). On the simulator's views of
    /// the validation photos' people (`ghd-frames` in docs/results.md, one thread, idle
    /// machine) a call takes 44 ms (median), the face stage 18 ms and the cut 17 ms of it.
    ///
    /// Not in [`GhdConfig::variants`], the detectors compared on photos: it is meant for
    /// frames (`pursuit eval detect --detectors ghd-cut-cnn-frames` scores it on photos too).
    pub fn cut_cnn_frames() -> Self {
        let mut g = Self::cut_cnn();
        g.name = "ghd-cut-cnn-frames".into();
        g.face.frames_around_heads = false;
        g.face.cnn = Some(MtcnnConfig::frames());
        if let Some(cut) = g.cut.as_mut() {
            cut.models = CutModels::Seeded;
        }
        g
    }

    /// Every variant that has a name: [`GhdConfig::variants`] and the station's live-frame
    /// detector [`GhdConfig::cut_cnn_frames`].
    pub fn named() -> Vec<GhdConfig> {
        let mut v = Self::variants();
        v.push(Self::cut_cnn_frames());
        v
    }

    /// The variant called `name` among [`GhdConfig::named`], if any.
    pub fn by_name(name: &str) -> Option<GhdConfig> {
        Self::named().into_iter().find(|v| v.name == name)
    }
}
