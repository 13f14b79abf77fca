// Resample.h: resampling between a Cartesian grid and a BCC volume, in both directions, with the
// paper's width-three Kaiser-windowed sinc (Section 9), linear interpolation or nearest sample.
// Sparse in, sparse out: only the neighbourhood of the active input is touched.
//
// Example: a 64³ Cartesian volume to BCC at the paper's density and at T = h, and back.
//
// @code
//     #include <bccvdb/io/RawIO.h>
//     #include <bccvdb/resample/Resample.h>
//
//     const openvdb::FloatGrid::Ptr fuel =
//         bccvdb::readRawCartesian("fuel.raw", openvdb::Coord(64), bccvdb::RawType::UInt8);
//     bccvdb::ResampleOptions options;                       // Kaiser, T = √2·h: 45×45×90
//     const bccvdb::BccFloatGrid optimal = bccvdb::resampleToBcc(*fuel, options);
//     options.scale = 1.0;                                   // T = h: 64×64×128, twice the samples
//     const bccvdb::BccFloatGrid dense = bccvdb::resampleToBcc(*fuel, options);
//     const openvdb::FloatGrid::Ptr back = bccvdb::resampleToCartesian(dense, options); // h = T
// @endcode
//
// Everything here only reads its input: concurrent calls on the same const input are fine. The
// resamplers run in parallel internally (TBB) unless ResampleOptions::threaded is false.
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/Interrupt.h>

#include <openvdb/openvdb.h>

#include <cstdint>

namespace bccvdb {

/// @brief Reconstruction filter used to read the input between its samples.
enum class ResampleFilter : std::uint8_t {
    /// Value of the nearest input sample (Cartesian: nearest voxel; BCC: nearest sample of
    /// either lattice).
    Nearest,
    /// Cartesian input: trilinear interpolation. BCC input: linear (barycentric) interpolation
    /// on the BCC Delaunay tetrahedron containing the point (docs/cell-geometry.md: one primary
    /// edge plus the perpendicular secondary edge), the BCC counterpart of trilinear.
    Linear,
    /// Kaiser-windowed sinc, separable: `h(x,y,z) = k(x)·k(y)·k(z)` with
    /// `k(d) = sinc(d)·I0(α√(1 − (d/τ)²))/I0(α)` for `|d| < τ`, 0 elsewhere, where
    /// `sinc(d) = sin(πd)/(πd)`, d is in units of the input's sample spacing, τ = kaiserRadius
    /// and α = kaiserAlpha (see ResampleOptions for how the paper's "width three" is read).
    ///
    /// The 1D weights of each output sample are divided by their sum, so that every output
    /// sample's weights sum to exactly 1: a truncated, windowed sinc is not a partition of unity
    /// (its weights sum to 1 ± a few 10⁻³ depending on the sub-sample offset), and without the
    /// division a constant region would come out with a small ripple that moves isosurfaces of
    /// flat data (the 8-bit data sets have large constant regions). With it, constants are
    /// reproduced exactly and the filter still interpolates (weights 1,0,… at sample points).
    ///
    /// Cartesian → BCC: the kernel is scaled to the Cartesian voxel size h and evaluated at each
    /// BCC sample's position. This is interpolation, as in the paper: no prefilter band-limits
    /// the data to the BCC lattice's (rhombic dodecahedral) spectrum first, so frequencies of
    /// the input outside it (towards the Cartesian spectrum's corners) alias.
    ///
    /// BCC → Cartesian: the result is `½·(Σ_p k_T(x−p) f(p) + Σ_s k_T(x−s) f(s))`: the same
    /// separable kernel scaled to T applied to each of the two cubic sub-lattices, each
    /// normalised to weight sum 1, and averaged. Averaging the two cancels the spectral replicas
    /// of each sub-lattice that are not replicas of the BCC lattice, so for data band-limited
    /// to the BCC lattice's spectrum nothing aliases; but the kernel's pass band is the cube
    /// `|ω_i| < π/T` = `π/(√2·h)` on each axis, half the volume of the BCC spectrum: content the
    /// BCC samples could carry beyond that cube (along the axes up to 2π/T) is attenuated, i.e.
    /// the result is as sharp as a cubic lattice of spacing T, not as sharp as the BCC lattice.
    /// A reconstruction matched to the BCC spectrum (e.g. Entezari's box splines) would be
    /// sharper and is not implemented.
    Kaiser,
};

/// @brief What to do with input that holds integers (e.g. 8-bit data stored as float).
enum class IntegerValues : std::uint8_t {
    Detect, ///< treat as integer input when every active value and the background are integers
    Yes,    ///< always round and clamp
    No,     ///< never round
};

/// The paper's ratio of the BCC spacing to the Cartesian one, T = √2·h: the BCC lattice with
/// 29% fewer samples that holds the same band-limited signal (Section 2).
constexpr double kOptimalBccScale = 1.41421356237309504880;
/// The scales ResampleOptions::scale may take: beyond them one lattice is so much finer than the
/// other that the kernel's taps, or the leaves, explode.
constexpr double kMinBccScale = 0.125, kMaxBccScale = 8.0;

/// @brief How resampleToBcc and resampleToCartesian resample. Every field has a default; `{}`
/// is the paper's setting (Kaiser, τ = 3, α = 8.93, T = √2·h).
struct ResampleOptions {
    ResampleFilter filter = ResampleFilter::Kaiser;
    /// @brief The BCC spacing over the Cartesian one, T = scale·h, in [1/8, 8]: √2 (the default,
    /// the paper's optimal density) or e.g. 1 (primary samples where the Cartesian ones are, and
    /// secondary ones at the cube centres: twice the samples). resampleToCartesian makes
    /// h = T/scale. Outside [1/8, 8] (or NaN) the resamplers throw openvdb::ValueError.
    double scale = kOptimalBccScale;
    /// @brief The output's spacing in world units (T for resampleToBcc, h for
    /// resampleToCartesian); when positive it sets the scale (T/h) instead of @c scale, which
    /// must then lie in [1/8, 8] too. 0 (the default) uses @c scale; negative or NaN:
    /// openvdb::ValueError.
    double spacing = 0.0;
    /// @brief Kaiser window radius τ, in units of the input's sample spacing: the kernel is
    /// non-zero for |d| < τ on each axis.
    ///
    /// The paper (Section 9) resamples "using a width three Kaiser windowed sinc with α=8.93",
    /// citing Theußl, Hauser & Gröller, "Mastering Windows: Improving Reconstruction" (VolVis
    /// 2000), which gives optimal α for "window widths of two, three, four and five". Theußl's
    /// window definitions (CESCG'99, the precursor of that paper) are written w(x, τ) and are
    /// non-zero for |x| < τ (e.g. "Rect(x,τ) = 1 for |x| < τ"), so the width τ is the
    /// half-extent. "Width three" is therefore read as radius τ = 3: support [−3, 3], up to 6
    /// taps per axis (216 in 3D); not a total support of 3 samples, which would make the
    /// windowed sinc hardly wider than linear interpolation (and a "width two" window a mere
    /// tent). The Kaiser window is read in the same notation, `I0(α√(1−(x/τ)²))/I0(α)` (α, not
    /// πα, multiplies the root). Both readings come from Theußl's notation and the cited
    /// paper's abstract; its own equations were not available to check.
    double kaiserRadius = 3.0;
    /// Kaiser window shape parameter α (> 0, finite). The radius and α are checked only for the
    /// Kaiser filter.
    double kaiserAlpha = 8.93;
    /// @brief Integer-valued input: round each output to the nearest integer and clamp it to
    /// the input's range of active values, so that the outputs are integers too and the
    /// paper's isovalues k + ½ never coincide with a sample (and windowed-sinc overshoot never
    /// leaves the input's range).
    IntegerValues integerValues = IntegerValues::Detect;
    /// @brief Keep the output inside the box that corresponds to the input's active bounding
    /// box (bccBoxForCartesianBox / cartesianBoxForBccBox), so that a dense input gives exactly
    /// the paper's dimensions. When false, every output sample whose kernel support touches
    /// active input is active, which reaches up to the kernel radius beyond the input.
    bool clipToBox = true;
    /// BCC → Cartesian only: the Cartesian index box to clip to instead of the derived one (the
    /// inverse of bccBoxForCartesianBox is ambiguous: 119 and 120 voxels both give 84 samples).
    /// Ignored when empty or when clipToBox is false.
    openvdb::CoordBBox cartesianBox;
    /// Run on several threads (TBB). The result does not depend on the thread count. When false
    /// the resampler's own loops run on the calling thread; a level-set output's final
    /// signedFloodFill is OpenVDB's, threaded either way.
    bool threaded = true;
    /// Progress and cancellation (Interrupt.h); null for none. Called from the worker threads.
    /// Interrupted, a resampling throws InterruptedError and frees every leaf it made.
    Interrupter* interrupter = nullptr;
};

// ---------------------------------------------------------------------------------------------
// Dimensions

/// @brief BCC dimensions of a dense X×Y×Z Cartesian volume (paper, Table 1 and Eq. 7):
/// `(floor(X/√2), floor(Y/√2), floor(Z·√2))`: samples per row and per column of each plane,
/// and the number of interleaved planes (even planes primary, odd planes secondary).
/// 40³ → 28×28×56, 64³ → 45×45×90, 120×120×34 → 84×84×48, 256×256×161 → 181×181×227.
/// Computed in exact integer arithmetic.
/// With @a scale s = T/h other than √2: `(floor(X/s), floor(Y/s), floor(2Z/s))` (64³ at s = 1:
/// 64×64×128).
/// @throw openvdb::ValueError for a scale outside [1/8, 8]. (Pure: thread-safe, as are the two
///        box functions below, which throw alike.)
openvdb::Coord bccDimensions(const openvdb::Coord& cartesianDim, double scale = kOptimalBccScale);

/// @brief The BCC index boxes that resampleToBcc fills for a Cartesian index box [a, b]
/// (spacing h, T = √2·h, primary (0,0,0) at Cartesian voxel (0,0,0)).
///
/// Reading voxel i as the cell [i·h, (i+1)·h) and BCC plane sample i as [i·T, (i+1)·T) (plane
/// kk as [kk·T/2, (kk+1)·T/2) along z), a BCC sample is kept when its cell lies inside the
/// cells of [a, b]. That gives: x and y indices `ceil(a/√2) … floor((b+1)/√2) − 1` on both
/// lattices, and planes `kk = ceil(a_z·√2) … floor((b_z+1)·√2) − 1`, where plane kk is primary
/// k = kk/2 for even kk and secondary k = (kk−1)/2 for odd kk. For a = 0 these are the counts
/// of bccDimensions.
/// With @a scale s = T/h, √2 replaced by s (x, y: `ceil(a/s) … floor((b+1)/s) − 1`; planes
/// `ceil(2a_z/s) … floor(2(b_z+1)/s) − 1`), in exact arithmetic for √2 and with a 1e-9 tolerance
/// for integer results otherwise.
BccBox bccBoxForCartesianBox(const openvdb::CoordBBox& cartesianBox, double scale = kOptimalBccScale);

/// @brief The Cartesian index box that resampleToCartesian fills for BCC index boxes, the
/// inverse of bccBoxForCartesianBox up to its ambiguity: the smallest box that maps back onto
/// the samples' rows and planes (x: `ceil(a·√2) … ceil((b+1)·√2) − 1` for sample indices a…b
/// of either lattice; z likewise from the planes with 1/√2). 28×28×56 → 40³. With @a scale s,
/// √2 replaced by s as in bccBoxForCartesianBox.
openvdb::CoordBBox cartesianBoxForBccBox(const BccBox& box, double scale = kOptimalBccScale);

// ---------------------------------------------------------------------------------------------
// Resampling

/// @brief Resample a Cartesian grid onto the BCC lattice with T = √2·h (or options.scale·h, or
/// options.spacing) whose primary sample (0,0,0) lies at the world position of voxel (0,0,0).
///
/// Active output samples: those whose kernel support (|d| < τ on every axis for Kaiser,
/// |d| < 1 for linear, the nearest voxel for nearest) contains at least one active input
/// voxel, and (with clipToBox) that lie in bccBoxForCartesianBox(input's active voxel box).
/// A dense X×Y×Z input therefore gives exactly the bccDimensions box. Input voxels that are
/// not active read as the tree stores them (inactive value, tile value or background).
/// Every inactive output sample, inside the output's leaves or not, reads the input's
/// background, so that a surface meeting the box closes against it as in the input.
/// Level-set input (GRID_LEVEL_SET) gives a level-set output, signed-flood-filled so that the
/// inside reads negative. The output grids keep the input's class (level set, fog volume),
/// units and user metadata.
///
/// Cost: separable per lattice (x, y, then z passes over leaf-sized blocks of 8³ output
/// samples with precomputed 1D weight tables), parallel over output leaves.
///
/// The output volume is named after the input grid (or "bcc" if it has none); both lattices
/// take the input's background. An input without active voxels gives an empty volume.
/// Progress: the primary lattice to 50%, the secondary to 95%.
///
/// @param input  a grid with a uniform, axis-aligned linear transform (voxel size h)
/// @param options  filter, spacing, clipping, threads, interrupter (ResampleOptions)
/// @throw openvdb::ValueError for other transforms or invalid options (kaiserRadius outside
///        [1, 8], non-positive α, a scale outside [1/8, 8], a negative spacing), or an output
///        that would not fit in memory (the plan's estimate, estimateResampleToBccBytes, checked
///        by checkAllocation in MemoryBudget.h before any output leaf is allocated)
/// @throw InterruptedError when options.interrupter asks to stop (every leaf made is freed)
/// @note Thread-safe: concurrent calls on the same const input are fine. Runs in parallel over
///       output leaves (TBB) unless options.threaded is false.
template <typename TreeT>
BccGrid<TreeT> resampleToBcc(
    const openvdb::Grid<TreeT>& input, const ResampleOptions& options = {});

/// @brief Resample a BCC volume onto the Cartesian grid with h = T/√2 (or T/options.scale, or
/// options.spacing) whose voxel (0,0,0) lies at primary sample (0,0,0).
///
/// Active output voxels: those whose reconstruction reads at least one active BCC sample
/// (Kaiser: |d| < τ·T per axis on either lattice; linear: a vertex of the containing
/// tetrahedron; nearest: the nearest sample), and (with clipToBox) that lie in
/// options.cartesianBox or else cartesianBoxForBccBox(the input's active index boxes). See
/// ResampleFilter for the reconstructions. The output grid is named after the volume and takes
/// the primary grid's background, class and metadata. Other conventions, refusals (here the
/// primary grid's transform must be uniform, axis-aligned and linear; the estimate is
/// estimateResampleToCartesianBytes), InterruptedError and thread-safety as for resampleToBcc.
/// Progress: the output leaves from 5% to 95%.
template <typename TreeT>
typename openvdb::Grid<TreeT>::Ptr resampleToCartesian(
    const BccGrid<TreeT>& input, const ResampleOptions& options = {});

/// Every filter, in the order of the enum. (These four name functions are thread-safe and never
/// throw.)
const std::vector<ResampleFilter>& allResampleFilters();
/// Command-line name: "nearest", "linear", "kaiser" ("?" for a value outside the enum).
const char* resampleFilterName(ResampleFilter f);
/// Parse a command-line name; false for an unknown one (the caller says what it accepts:
/// resampleFilterNames()).
bool parseResampleFilter(const std::string& name, ResampleFilter& out);
/// "nearest, linear, kaiser", for messages and help.
std::string resampleFilterNames();

/// @brief Peak heap of resampleToBcc(@a input, @a options), from the plan it executes: the
/// candidate output leaves of each lattice (those whose kernel support meets an active input
/// region, clipped as the output is), each counted as a leaf under the internal nodes they
/// need (TreeMemory.h), their pointers and weight tables, and each worker thread's scratch.
/// resampleToBcc computes the same plan once and checks this figure before it allocates.
/// Computing it walks the input's active leaves and tiles (no output is allocated); the worker
/// scratch counted depends on the current TBB arena's thread count. Thread-safe.
/// @return bytes; 0 for an input without active voxels
/// @throw openvdb::ValueError for invalid options or transforms, as resampleToBcc (never for
///        memory: this is the figure that is checked)
template <typename TreeT>
std::uint64_t estimateResampleToBccBytes(
    const openvdb::Grid<TreeT>& input, const ResampleOptions& options = {});

/// @brief Peak heap of resampleToCartesian(@a input, @a options), as estimateResampleToBccBytes
/// (one output tree fed by both lattices).
template <typename TreeT>
std::uint64_t estimateResampleToCartesianBytes(
    const BccGrid<TreeT>& input, const ResampleOptions& options = {});

/// @brief The 1D Kaiser-windowed sinc k(d) of ResampleFilter::Kaiser, before normalisation.
/// @param d       offset in sample spacings
/// @param radius  window radius τ (k = 0 for |d| ≥ τ)
/// @param alpha   window shape α
/// @return the weight (dimensionless). Pure: thread-safe, never throws.
double kaiserWindowedSinc(double d, double radius, double alpha);

extern template BccGrid<openvdb::FloatTree> resampleToBcc<openvdb::FloatTree>(
    const openvdb::FloatGrid&, const ResampleOptions&);
extern template BccGrid<openvdb::DoubleTree> resampleToBcc<openvdb::DoubleTree>(
    const openvdb::DoubleGrid&, const ResampleOptions&);
extern template openvdb::FloatGrid::Ptr resampleToCartesian<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, const ResampleOptions&);
extern template openvdb::DoubleGrid::Ptr resampleToCartesian<openvdb::DoubleTree>(
    const BccGrid<openvdb::DoubleTree>&, const ResampleOptions&);
extern template std::uint64_t estimateResampleToBccBytes<openvdb::FloatTree>(
    const openvdb::FloatGrid&, const ResampleOptions&);
extern template std::uint64_t estimateResampleToBccBytes<openvdb::DoubleTree>(
    const openvdb::DoubleGrid&, const ResampleOptions&);
extern template std::uint64_t estimateResampleToCartesianBytes<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, const ResampleOptions&);
extern template std::uint64_t estimateResampleToCartesianBytes<openvdb::DoubleTree>(
    const BccGrid<openvdb::DoubleTree>&, const ResampleOptions&);

} // namespace bccvdb
