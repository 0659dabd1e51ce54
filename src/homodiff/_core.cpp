// homodiff._core: thin nanobind binding of the C core (core/include/homodiff).
//
// No policy here (that is homodiff/differentiators.py): a "bank" holds one C
// state per channel (hd_diff_* or hd_cascade_*) and runs the C process /
// process_dt / step / step_dt over C-contiguous arrays shaped (channels,
// samples), with the GIL released for blocks; a single differentiator bank
// runs all its channels in one process_multi call. Both flavours of the core
// are bound from one template: DiffBank / CascadeBank (hd_*_f64, float64
// arrays) and DiffBankF32 / CascadeBankF32 (hd_*_f32, float32 arrays: the
// recursion runs in float, nothing is computed in double). The parameters
// come as Python floats and are rounded to the flavour's type.
//
// Outputs use one layout for both kinds (docs/methods.md, Cascade):
//   out[0] = position (stage 0 z1), out[j] = stage j-1 z2 (j-th derivative),
// so a single differentiator has 2 output rows and a K-stage cascade K + 1.
//
// Saved states are two plain arrays, reals (z1, z2, eps, gap) and counts
// (started, steps, inside_sd, inside_sd2, rejected, saturated), one column per
// channel and stage; `load` rebuilds every C struct from a fresh init and then
// sets the fields, and changes nothing if a value is bad. The saved reals are
// float64 in both flavours (a float widens exactly, so an f32 state saved and
// loaded again is bitwise the same).

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

extern "C" {
#include "homodiff/homodiff.h"
#include "homodiff/offline.h"
}

namespace nb = nanobind;

void bind_family(nb::module_ &m);  // _family.cpp
void bind_linear(nb::module_ &m);  // _linear.cpp

namespace {

template <class T>
using CArr2T = nb::ndarray<const T, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
template <class T>
using CArr1T = nb::ndarray<const T, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
template <class T>
using OArr3T = nb::ndarray<T, nb::ndim<3>, nb::c_contig, nb::device::cpu>;
template <class T>
using OArr2T = nb::ndarray<T, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using CArr2 = CArr2T<double>;
using OArr2 = OArr2T<double>;
using OU64 = nb::ndarray<uint64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using CU64_2 = nb::ndarray<const uint64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

// offline_combine's kernel for K outputs (K known at compile time: the sums
// unroll into registers). out[i,c,s] = sum_j b[i,j] r[j,c,M-1-s] + sum_j
// a[i,j] f[j,c,s], summed in that order for every sample.
template <size_t K>
void combine_k(const double *a, const double *b, const double *f, const double *r, double *o,
               size_t C, size_t M) {
    for (size_t c = 0; c < C; ++c) {
        const double *fc = f + c * M, *rc = r + c * M;
        double *oc = o + c * M;
        for (size_t s = 0; s < M; ++s) {
            double fv[K], rv[K];
            for (size_t j = 0; j < K; ++j) {
                fv[j] = fc[j * C * M + s];
                rv[j] = rc[j * C * M + (M - 1 - s)];
            }
            for (size_t i = 0; i < K; ++i) {
                double acc = 0.0;
                for (size_t j = 0; j < K; ++j) acc += b[i * K + j] * rv[j];
                for (size_t j = 0; j < K; ++j) acc += a[i * K + j] * fv[j];
                oc[i * C * M + s] = acc;
            }
        }
    }
}

// The C API of one flavour (homodiff_flavour.h), by its real type.
template <class T>
struct Fl;
#define HD_BIND_FLAVOUR(T_, S_)                                                        \
    template <>                                                                        \
    struct Fl<T_> {                                                                    \
        using params = hd_params_##S_;                                                 \
        using diff = hd_diff_##S_;                                                     \
        using cascade = hd_cascade_##S_;                                               \
        static constexpr auto diff_init = &hd_diff_##S_##_init;                        \
        static constexpr auto diff_reset = &hd_diff_##S_##_reset;                      \
        static constexpr auto diff_step = &hd_diff_##S_##_step;                        \
        static constexpr auto diff_step_dt = &hd_diff_##S_##_step_dt;                  \
        static constexpr auto diff_multi = &hd_diff_##S_##_process_multi;              \
        static constexpr auto diff_multi_dt = &hd_diff_##S_##_process_multi_dt;        \
        static constexpr auto cascade_init = &hd_cascade_##S_##_init;                  \
        static constexpr auto cascade_reset = &hd_cascade_##S_##_reset;                \
        static constexpr auto cascade_step = &hd_cascade_##S_##_step;                  \
        static constexpr auto cascade_step_dt = &hd_cascade_##S_##_step_dt;            \
        static constexpr auto cascade_process = &hd_cascade_##S_##_process;            \
        static constexpr auto cascade_process_dt = &hd_cascade_##S_##_process_dt;      \
        static constexpr auto diff_offline = &hd_offline_diff_##S_##_backward;         \
        static constexpr auto cascade_offline = &hd_offline_cascade_##S_##_backward;   \
    };
HD_BIND_FLAVOUR(double, f64)
HD_BIND_FLAVOUR(float, f32)
#undef HD_BIND_FLAVOUR

// One stage's parameters as passed from Python: method, lambda1, lambda2, mu,
// alpha, theta (h is common to every stage of a bank).
using StageSpec = std::tuple<int, double, double, double, double, double>;

template <class T>
typename Fl<T>::params make_params(int method, double h, double l1, double l2, double mu,
                                   double alpha, double theta) {
    typename Fl<T>::params p;
    p.method = static_cast<hd_method>(method);
    p.h = static_cast<T>(h);
    p.lambda1 = static_cast<T>(l1);
    p.lambda2 = static_cast<T>(l2);
    p.mu = static_cast<T>(mu);
    p.alpha = static_cast<T>(alpha);
    p.theta = static_cast<T>(theta);
    return p;
}

template <class T>
std::vector<typename Fl<T>::params> make_stages(const std::vector<StageSpec> &specs, double h) {
    std::vector<typename Fl<T>::params> out;
    out.reserve(specs.size());
    for (const auto &s : specs)
        out.push_back(make_params<T>(std::get<0>(s), h, std::get<1>(s), std::get<2>(s),
                                     std::get<3>(s), std::get<4>(s), std::get<5>(s)));
    return out;
}

[[noreturn]] void fail_status(int status) {
    throw nb::value_error(hd_strerror(static_cast<hd_status>(status)));
}

// ---- uniform access to the stages of the two state kinds, both flavours ----

inline unsigned n_stages(const hd_diff_f64 &) { return 1; }
inline unsigned n_stages(const hd_diff_f32 &) { return 1; }
inline unsigned n_stages(const hd_cascade_f64 &c) { return c.n_stages; }
inline unsigned n_stages(const hd_cascade_f32 &c) { return c.n_stages; }
inline hd_diff_f64 &stage(hd_diff_f64 &s, unsigned) { return s; }
inline hd_diff_f32 &stage(hd_diff_f32 &s, unsigned) { return s; }
inline hd_diff_f64 &stage(hd_cascade_f64 &c, unsigned k) { return c.stage[k]; }
inline hd_diff_f32 &stage(hd_cascade_f32 &c, unsigned k) { return c.stage[k]; }
inline const hd_diff_f64 &stage(const hd_diff_f64 &s, unsigned) { return s; }
inline const hd_diff_f32 &stage(const hd_diff_f32 &s, unsigned) { return s; }
inline const hd_diff_f64 &stage(const hd_cascade_f64 &c, unsigned k) { return c.stage[k]; }
inline const hd_diff_f32 &stage(const hd_cascade_f32 &c, unsigned k) { return c.stage[k]; }

// The kind of a state type: a single differentiator or a cascade, of real T.
template <class S>
struct Kind;
template <>
struct Kind<hd_diff_f64> { using T = double; static constexpr bool cascade = false; };
template <>
struct Kind<hd_diff_f32> { using T = float; static constexpr bool cascade = false; };
template <>
struct Kind<hd_cascade_f64> { using T = double; static constexpr bool cascade = true; };
template <>
struct Kind<hd_cascade_f32> { using T = float; static constexpr bool cascade = true; };

// Block of n samples of C channels, planar: y (C, n), output j = 0..K in
// rows[j], a (C, n) block of its own (one array for all outputs in `process`,
// caller-owned separate arrays in `process_into`; the same C calls either
// way, so the results are bitwise equal). A single differentiator runs every
// channel in one process_multi call per group (the channel loop inside the
// time loop; bitwise equal to one process call per channel); a cascade runs
// its channels one after the other. The multi calls take at most kGroup
// channels each: enough to overlap the recursions, few enough that the
// 3 * kGroup streams of a planar block stay in the cache and the
// prefetchers' reach. h: per-sample periods or nullptr.
constexpr size_t kGroup = 16;
template <class S, class T>
void run_block(S *s, size_t C, const T *y, const T *h, T *const *rows, size_t n) {
    using F = Fl<T>;
    if constexpr (!Kind<S>::cascade) {
        const ptrdiff_t cs = static_cast<ptrdiff_t>(n);
        for (size_t g = 0; g < C; g += kGroup) {
            const size_t m = std::min(kGroup, C - g);
            if (h)
                F::diff_multi_dt(s + g, m, y + g * n, cs, 1, h, rows[0] + g * n,
                                 rows[1] + g * n, cs, 1, n);
            else
                F::diff_multi(s + g, m, y + g * n, cs, 1, rows[0] + g * n, rows[1] + g * n,
                              cs, 1, n);
        }
    } else {
        std::vector<T *> ptr(s[0].n_stages + 1);
        for (size_t i = 0; i < C; ++i) {
            for (size_t j = 0; j < ptr.size(); ++j) ptr[j] = rows[j] + i * n;
            if (h)
                F::cascade_process_dt(&s[i], y + i * n, h, ptr.data(), n);
            else
                F::cascade_process(&s[i], y + i * n, ptr.data(), n);
        }
    }
}
// One sample; out: K + 1 values. dt < 0: the nominal period.
template <class S, class T>
void step_one(S &s, T y, T dt, bool use_dt, T *out) {
    using F = Fl<T>;
    if constexpr (!Kind<S>::cascade) {
        if (use_dt)
            F::diff_step_dt(&s, y, dt, &out[0], &out[1]);
        else
            F::diff_step(&s, y, &out[0], &out[1]);
    } else {
        if (use_dt)
            F::cascade_step_dt(&s, y, dt, out);
        else
            F::cascade_step(&s, y, out);
    }
}
template <class S>
void reset_one(S &s) {
    using F = Fl<typename Kind<S>::T>;
    if constexpr (!Kind<S>::cascade)
        F::diff_reset(&s);
    else
        F::cascade_reset(&s);
}

template <class S>
class Bank {
public:
    using T = typename Kind<S>::T;
    using YArr = CArr2T<T>;
    using HArr = CArr1T<T>;
    using OArr = OArr3T<T>;
    using OArr2x = OArr2T<T>;

    Bank(const S &proto, size_t channels) : proto_(proto), st_(channels, proto) {}

    size_t channels() const { return st_.size(); }
    unsigned stages() const { return n_stages(proto_); }
    unsigned outputs() const { return n_stages(proto_) + 1; }

    void reset() {
        for (auto &s : st_) reset_one(s);
    }

    void process(YArr y, OArr out) {
        const size_t C = check_block(y, out);
        const size_t n = y.shape(1);
        if (C == 0 || n == 0) return;
        run(y, nullptr, split(out.data(), C, n));
    }

    void process_dt(YArr y, HArr h, OArr out) {
        const size_t C = check_block(y, out);
        const size_t n = y.shape(1);
        check_periods(h, n);
        if (C == 0 || n == 0) return;
        run(y, h.data(), split(out.data(), C, n));
    }

    // Caller-owned outputs: outs is a sequence of K+1 arrays (C, n), one per
    // output, each C-contiguous (the Python layer checks dtype, writeability
    // and overlaps before calling).
    void process_into(YArr y, std::vector<OArr2x> outs) {
        const size_t n = y.shape(1);
        const std::vector<T *> rows = check_outs(y, outs);
        if (y.shape(0) == 0 || n == 0) return;
        run(y, nullptr, rows);
    }

    void process_dt_into(YArr y, HArr h, std::vector<OArr2x> outs) {
        const size_t n = y.shape(1);
        const std::vector<T *> rows = check_outs(y, outs);
        check_periods(h, n);
        if (y.shape(0) == 0 || n == 0) return;
        run(y, h.data(), rows);
    }

    // One sample per channel: y (C,), out (K+1, C).
    void step(HArr y, OArr2x out) { step_all(y, out, T(0), false); }
    void step_dt(HArr y, double dt, OArr2x out) { step_all(y, out, static_cast<T>(dt), true); }

    // Scalar fast path of the streaming objects (one channel): K+1 floats.
    nb::tuple step1(double y) {
        if (st_.size() != 1) throw nb::value_error("step1: the bank must have one channel");
        T buf[HD_CASCADE_MAX_STAGES + 1];
        step_one(st_[0], static_cast<T>(y), T(0), false, buf);
        return pack(buf);
    }

    nb::tuple step1_dt(double y, double dt) {
        if (st_.size() != 1) throw nb::value_error("step1_dt: the bank must have one channel");
        T buf[HD_CASCADE_MAX_STAGES + 1];
        step_one(st_[0], static_cast<T>(y), static_cast<T>(dt), true, buf);
        return pack(buf);
    }

    // The offline mode's backward pass fused with the combination of the two
    // passes (homodiff/offline.h; docs/methods.md, "Offline mode"): y (C, n)
    // read from its last sample to its first by the channels' states (carried
    // on), fwd (K, C, n) the forward pass's outputs, overwritten in place by
    // D = mf F + mb R at each sample (mf, mb (K, K)); GIL released. Returns the
    // core's status (HD_OK: every sample accepted).
    int offline_backward(YArr y, CArr2T<T> mf, CArr2T<T> mb, OArr fwd) {
        const size_t C = check_block(y, fwd);
        const size_t n = y.shape(1), K = outputs();
        if (mf.shape(0) != K || mf.shape(1) != K || mb.shape(0) != K || mb.shape(1) != K)
            throw nb::value_error("offline_backward: mf and mb must be (outputs, outputs)");
        if (C == 0 || n == 0) return HD_OK;
        const std::vector<T *> rows = split(fwd.data(), C, n);
        const T *yp = y.data(), *a = mf.data(), *b = mb.data();
        const ptrdiff_t cs = static_cast<ptrdiff_t>(n);
        nb::gil_scoped_release release;
        if constexpr (Kind<S>::cascade)
            return Fl<T>::cascade_offline(st_.data(), C, yp, cs, a, b, rows.data(), cs, n);
        else
            return Fl<T>::diff_offline(st_.data(), C, yp, cs, a, b, rows.data(), cs, n);
    }

    // Saved state: reals (4, C*K) = z1, z2, eps, gap and counts (6, C*K) =
    // started, steps, inside_sd, inside_sd2, rejected, saturated; column
    // c * K + k is stage k of channel c (channel-major).
    void dump(OArr2 reals, OU64 counts) const {
        const size_t m = st_.size() * stages();
        check_shape(reals.shape(0), reals.shape(1), 4, m, "reals");
        check_shape(counts.shape(0), counts.shape(1), 6, m, "counts");
        const unsigned K = stages();
        double *r = reals.data();
        uint64_t *q = counts.data();
        for (size_t c = 0; c < st_.size(); ++c) {
            for (unsigned k = 0; k < K; ++k) {
                const auto &d = stage(st_[c], k);
                const size_t i = c * K + k;
                r[0 * m + i] = d.z1;
                r[1 * m + i] = d.z2;
                r[2 * m + i] = d.eps;
                r[3 * m + i] = d.gap;
                q[0 * m + i] = d.started ? 1u : 0u;
                q[1 * m + i] = d.diag.steps;
                q[2 * m + i] = d.diag.inside_sd;
                q[3 * m + i] = d.diag.inside_sd2;
                q[4 * m + i] = d.diag.rejected;
                q[5 * m + i] = d.diag.saturated;
            }
        }
    }

    // Rebuilds every struct from a fresh init (proto_) and sets the fields
    // (rounded to T; a value finite in double but not in T is refused).
    // Returns "" on success, else a message naming the bad field (nothing is
    // changed then).
    std::string load(CArr2 reals, CU64_2 counts) {
        const size_t m = st_.size() * stages();
        check_shape(reals.shape(0), reals.shape(1), 4, m, "reals");
        check_shape(counts.shape(0), counts.shape(1), 6, m, "counts");
        const unsigned K = stages();
        const double *r = reals.data();
        const uint64_t *q = counts.data();
        std::vector<S> next(st_.size(), proto_);
        for (size_t c = 0; c < next.size(); ++c) {
            for (unsigned k = 0; k < K; ++k) {
                auto &d = stage(next[c], k);
                const size_t i = c * K + k;
                const bool on = q[0 * m + i] != 0;
                const T g = static_cast<T>(r[3 * m + i]);
                if (!std::isfinite(g) || g < T(0))
                    return "gap must be finite and >= 0 (channel-stage index " +
                           std::to_string(i) + ")";
                T v[3];
                for (int f = 0; f < 3; ++f) v[f] = static_cast<T>(r[f * m + i]);
                if (on) {
                    const char *names[3] = {"z1", "z2", "eps"};
                    for (int f = 0; f < 3; ++f)
                        if (!std::isfinite(v[f]))
                            return std::string(names[f]) +
                                   " must be finite in a started state (channel-stage index " +
                                   std::to_string(i) + ")";
                }
                d.z1 = v[0];
                d.z2 = v[1];
                d.eps = v[2];
                d.gap = g;
                d.started = on ? 1 : 0;
                d.diag.steps = q[1 * m + i];
                d.diag.inside_sd = q[2 * m + i];
                d.diag.inside_sd2 = q[3 * m + i];
                d.diag.rejected = q[4 * m + i];
                d.diag.saturated = q[5 * m + i];
            }
        }
        st_.swap(next);
        return std::string();
    }

private:
    static void check_shape(size_t rows, size_t cols, size_t want_rows, size_t want_cols,
                            const char *name) {
        if (rows != want_rows || cols != want_cols)
            throw nb::value_error((std::string("state array ") + name + " is shaped (" +
                                   std::to_string(rows) + ", " + std::to_string(cols) +
                                   "), expected (" + std::to_string(want_rows) + ", " +
                                   std::to_string(want_cols) + ")")
                                      .c_str());
    }

    size_t check_block(const YArr &y, const OArr &out) const {
        const size_t C = st_.size();
        if (y.shape(0) != C)
            throw nb::value_error("process: y has a wrong number of channels");
        if (out.shape(0) != outputs() || out.shape(1) != C || out.shape(2) != y.shape(1))
            throw nb::value_error("process: out must be shaped (outputs, channels, samples)");
        return C;
    }

    static void check_periods(const HArr &h, size_t n) {
        if (h.shape(0) != n)
            throw nb::value_error("process_dt: h must have one period per sample");
    }

    std::vector<T *> split(T *out, size_t C, size_t n) const {
        std::vector<T *> rows(outputs());
        for (size_t j = 0; j < rows.size(); ++j) rows[j] = out + j * C * n;
        return rows;
    }

    std::vector<T *> check_outs(const YArr &y, std::vector<OArr2x> &outs) const {
        const size_t C = st_.size();
        if (y.shape(0) != C)
            throw nb::value_error("process: y has a wrong number of channels");
        if (outs.size() != outputs())
            throw nb::value_error("process_into: outs must hold one array per output");
        std::vector<T *> rows(outs.size());
        for (size_t j = 0; j < outs.size(); ++j) {
            if (outs[j].shape(0) != C || outs[j].shape(1) != y.shape(1))
                throw nb::value_error("process_into: each out must be shaped (channels, samples)");
            rows[j] = outs[j].data();
        }
        return rows;
    }

    // y (C, n), optional periods h (n,), output rows: the C calls, GIL released.
    void run(const YArr &y, const T *h, const std::vector<T *> &rows) {
        const size_t C = st_.size();
        const size_t n = y.shape(1);
        const T *yp = y.data();
        nb::gil_scoped_release release;
        run_block(st_.data(), C, yp, h, rows.data(), n);
    }

    void step_all(const HArr &y, OArr2x &out, T dt, bool use_dt) {
        const size_t C = st_.size();
        if (y.shape(0) != C) throw nb::value_error("step: y has a wrong number of channels");
        if (out.shape(0) != outputs() || out.shape(1) != C)
            throw nb::value_error("step: out must be shaped (outputs, channels)");
        T buf[HD_CASCADE_MAX_STAGES + 1];
        const unsigned K1 = outputs();
        for (size_t c = 0; c < C; ++c) {
            step_one(st_[c], y.data()[c], dt, use_dt, buf);
            for (unsigned j = 0; j < K1; ++j) out.data()[j * C + c] = buf[j];
        }
    }

    nb::tuple pack(const T *buf) const {
        const unsigned K1 = outputs();
        nb::list l;
        for (unsigned j = 0; j < K1; ++j) l.append(nb::float_(static_cast<double>(buf[j])));
        return nb::tuple(l);
    }

    S proto_;            // a fresh, validated init state
    std::vector<S> st_;  // one per channel
};

template <class T>
Bank<typename Fl<T>::diff> *new_diff_bank(int method, double h, double l1, double l2,
                                          double mu, double alpha, double theta,
                                          size_t channels) {
    auto p = make_params<T>(method, h, l1, l2, mu, alpha, theta);
    typename Fl<T>::diff proto;
    const hd_status s = Fl<T>::diff_init(&proto, &p);
    if (s != HD_OK) fail_status(s);
    return new Bank<typename Fl<T>::diff>(proto, channels);
}

template <class T>
Bank<typename Fl<T>::cascade> *new_cascade_bank(const std::vector<StageSpec> &specs, double h,
                                                size_t channels) {
    std::vector<typename Fl<T>::params> p = make_stages<T>(specs, h);
    typename Fl<T>::cascade proto;
    const hd_status s =
        Fl<T>::cascade_init(&proto, p.data(), static_cast<unsigned>(p.size()));
    if (s != HD_OK) fail_status(s);
    return new Bank<typename Fl<T>::cascade>(proto, channels);
}

template <class B>
void bind_bank(nb::module_ &m, const char *name, const char *doc) {
    nb::class_<B>(m, name, doc)
        .def_prop_ro("channels", &B::channels)
        .def_prop_ro("stages", &B::stages)
        .def_prop_ro("outputs", &B::outputs)
        .def("reset", &B::reset, "Every channel back to its fresh init state.")
        .def("process", &B::process, nb::arg("y"), nb::arg("out").noconvert(),
             "y (C, n) -> out (K+1, C, n); GIL released.")
        .def("process_dt", &B::process_dt, nb::arg("y"), nb::arg("h"),
             nb::arg("out").noconvert(),
             "y (C, n), per-sample periods h (n,) -> out (K+1, C, n); GIL released.")
        .def("process_into", &B::process_into, nb::arg("y"), nb::arg("outs").noconvert(),
             "y (C, n) -> outs: K+1 caller-owned arrays (C, n); GIL released.")
        .def("process_dt_into", &B::process_dt_into, nb::arg("y"), nb::arg("h"),
             nb::arg("outs").noconvert(),
             "y (C, n), per-sample periods h (n,) -> outs: K+1 arrays (C, n); GIL released.")
        .def("step", &B::step, nb::arg("y"), nb::arg("out").noconvert(),
             "One sample per channel: y (C,) -> out (K+1, C).")
        .def("step_dt", &B::step_dt, nb::arg("y"), nb::arg("dt"), nb::arg("out").noconvert(),
             "One sample per channel with period dt: y (C,) -> out (K+1, C).")
        .def("step1", &B::step1, nb::arg("y"), "One channel, one sample -> K+1 floats.")
        .def("step1_dt", &B::step1_dt, nb::arg("y"), nb::arg("dt"),
             "One channel, one sample with period dt -> K+1 floats.")
        .def("offline_backward", &B::offline_backward, nb::arg("y"), nb::arg("mf"),
             nb::arg("mb"), nb::arg("fwd").noconvert(),
             "The offline backward pass over y (C, n) from its end, fused with the "
             "combination: fwd (K, C, n) <- mf F + mb R in place (homodiff/offline.h); "
             "GIL released; returns the core's status.")
        .def("dump", &B::dump, nb::arg("reals").noconvert(), nb::arg("counts").noconvert(),
             "Copies the C states into reals (4, C*K: z1, z2, eps, gap) and counts "
             "(6, C*K: started, steps, inside_sd, inside_sd2, rejected, saturated).")
        .def("load", &B::load, nb::arg("reals"), nb::arg("counts"),
             "Rebuilds the C states from the arrays of dump; returns '' or an error "
             "message (then nothing changed).");
}

}  // namespace

NB_MODULE(_core, m) {
    m.doc() = "Thin binding of the homodiff C core (see homodiff.differentiators).";

    m.attr("VERSION") = nb::make_tuple(HOMODIFF_VERSION_MAJOR, HOMODIFF_VERSION_MINOR,
                                       HOMODIFF_VERSION_PATCH);
    m.attr("METHOD_COUNT") = HD_METHOD_COUNT;
    m.attr("CASCADE_MAX_STAGES") = HD_CASCADE_MAX_STAGES;

    nb::dict status;
    status["OK"] = static_cast<int>(HD_OK);
    status["REJECTED_SAMPLE"] = static_cast<int>(HD_REJECTED_SAMPLE);
    status["REJECTED_PERIOD"] = static_cast<int>(HD_REJECTED_PERIOD);
    status["ERR_NULL"] = static_cast<int>(HD_ERR_NULL);
    status["ERR_METHOD"] = static_cast<int>(HD_ERR_METHOD);
    status["ERR_H"] = static_cast<int>(HD_ERR_H);
    status["ERR_LAMBDA1"] = static_cast<int>(HD_ERR_LAMBDA1);
    status["ERR_LAMBDA2"] = static_cast<int>(HD_ERR_LAMBDA2);
    status["ERR_MU"] = static_cast<int>(HD_ERR_MU);
    status["ERR_ALPHA"] = static_cast<int>(HD_ERR_ALPHA);
    status["ERR_THETA"] = static_cast<int>(HD_ERR_THETA);
    status["ERR_STAGES"] = static_cast<int>(HD_ERR_STAGES);
    status["ERR_STATE"] = static_cast<int>(HD_ERR_STATE);
    m.attr("STATUS") = status;

    // The offline mode's weighted combination of its two passes, one pass over
    // the samples (homodiff.offline.Combination; docs/methods.md, "Offline
    // mode", after Fraser & Potter 1969): out[i,c,s] = sum_j mb[i,j] r[j,c,m-1-s]
    // + sum_j mf[i,j] f[j,c,s], summed in that order for every sample (the
    // result does not depend on how the record is cut into blocks). r holds the
    // backward pass's outputs in its own (reversed) time order; out may be f
    // itself (each sample's inputs are read before its outputs are written),
    // not r. K (outputs) in [1, 8]: the family's largest order is 7.
    m.def(
        "offline_combine",
        [](CArr2 mf, CArr2 mb, nb::ndarray<const double, nb::ndim<3>, nb::c_contig, nb::device::cpu> f,
           nb::ndarray<const double, nb::ndim<3>, nb::c_contig, nb::device::cpu> r, OArr3T<double> out) {
            const size_t K = f.shape(0), C = f.shape(1), M = f.shape(2);
            if (mf.shape(0) != K || mf.shape(1) != K || mb.shape(0) != K || mb.shape(1) != K ||
                r.shape(0) != K || r.shape(1) != C || r.shape(2) != M || out.shape(0) != K ||
                out.shape(1) != C || out.shape(2) != M)
                throw std::invalid_argument("offline_combine: shapes must be mf, mb (K, K) and "
                                            "f, r, out (K, C, m)");
            if (K < 1 || K > 8) throw std::invalid_argument("offline_combine: K must be in [1, 8]");
            const double *F = f.data(), *R = r.data(), *A = mf.data(), *B = mb.data();
            double *O = out.data();
            nb::gil_scoped_release nogil;
            static void (*const kernels[8])(const double *, const double *, const double *,
                                            const double *, double *, size_t, size_t) = {
                combine_k<1>, combine_k<2>, combine_k<3>, combine_k<4>,
                combine_k<5>, combine_k<6>, combine_k<7>, combine_k<8>};
            kernels[K - 1](A, B, F, R, O, C, M);
        },
        nb::arg("mf"), nb::arg("mb"), nb::arg("f"), nb::arg("r"), nb::arg("out"),
        "The offline weighted combination out = mf f + mb reversed(r), per sample.");
    m.def("strerror", [](int s) { return std::string(hd_strerror(static_cast<hd_status>(s))); },
          nb::arg("status"), "hd_strerror: description of a status code.");
    m.def("method_name",
          [](int method) -> nb::object {
              const char *s = hd_method_name(static_cast<hd_method>(method));
              if (!s) return nb::none();
              return nb::str(s);
          },
          nb::arg("method"), "hd_method_name; None for an unknown value.");
    m.def("method_from_name",
          [](const std::string &name) -> int {
              hd_method meth;
              const hd_status s = hd_method_from_name(name.c_str(), &meth);
              return s == HD_OK ? static_cast<int>(meth) : static_cast<int>(s);
          },
          nb::arg("name"), "hd_method_from_name: the method value, or ERR_METHOD (< 0).");
    m.def("uses_gains",
          [](int method) { return hd_method_uses_gains(static_cast<hd_method>(method)) != 0; },
          nb::arg("method"));
    m.def("uses_theta",
          [](int method) { return hd_method_uses_theta(static_cast<hd_method>(method)) != 0; },
          nb::arg("method"));
    m.def("has_projector",
          [](int method) { return hd_method_has_projector(static_cast<hd_method>(method)) != 0; },
          nb::arg("method"));

    m.def("diff_check",
          [](int method, double h, double l1, double l2, double mu, double alpha,
             double theta) {
              hd_params_f64 p = make_params<double>(method, h, l1, l2, mu, alpha, theta);
              hd_diff_f64 tmp;
              return static_cast<int>(hd_diff_f64_init(&tmp, &p));
          },
          nb::arg("method"), nb::arg("h"), nb::arg("lambda1"), nb::arg("lambda2"),
          nb::arg("mu"), nb::arg("alpha"), nb::arg("theta"),
          "Status of hd_diff_f64_init for these parameters (the C ranges are the truth).");
    m.def("cascade_check",
          [](const std::vector<StageSpec> &specs, double h) {
              std::vector<hd_params_f64> p = make_stages<double>(specs, h);
              p.push_back(make_params<double>(0, h, 1.0, 1.0, 1.0, 1.0, 0.0));  // never read: keeps
              hd_cascade_f64 tmp;                                   // data() non-NULL
              return static_cast<int>(
                  hd_cascade_f64_init(&tmp, p.data(), static_cast<unsigned>(specs.size())));
          },
          nb::arg("stages"), nb::arg("h"),
          "Status of hd_cascade_f64_init; stages: (method, lambda1, lambda2, mu, alpha, theta).");

    bind_bank<Bank<hd_diff_f64>>(m, "DiffBank", "One hd_diff_f64 state per channel.");
    m.def("new_diff_bank", &new_diff_bank<double>, nb::arg("method"), nb::arg("h"),
          nb::arg("lambda1"), nb::arg("lambda2"), nb::arg("mu"), nb::arg("alpha"),
          nb::arg("theta"), nb::arg("channels"), nb::rv_policy::take_ownership);
    bind_bank<Bank<hd_cascade_f64>>(m, "CascadeBank", "One hd_cascade_f64 state per channel.");
    m.def("new_cascade_bank", &new_cascade_bank<double>, nb::arg("stages"), nb::arg("h"),
          nb::arg("channels"), nb::rv_policy::take_ownership);
    // float flavour: the same banks over hd_*_f32 and float32 arrays
    bind_bank<Bank<hd_diff_f32>>(m, "DiffBankF32",
                                 "One hd_diff_f32 state per channel (float32 arrays).");
    m.def("new_diff_bank_f32", &new_diff_bank<float>, nb::arg("method"), nb::arg("h"),
          nb::arg("lambda1"), nb::arg("lambda2"), nb::arg("mu"), nb::arg("alpha"),
          nb::arg("theta"), nb::arg("channels"), nb::rv_policy::take_ownership,
          "hd_diff_f32_init of the parameters rounded to float; ValueError if invalid.");
    bind_bank<Bank<hd_cascade_f32>>(m, "CascadeBankF32",
                                    "One hd_cascade_f32 state per channel (float32 arrays).");
    m.def("new_cascade_bank_f32", &new_cascade_bank<float>, nb::arg("stages"), nb::arg("h"),
          nb::arg("channels"), nb::rv_policy::take_ownership,
          "hd_cascade_f32_init of the stages rounded to float; ValueError if invalid.");
    bind_family(m);
    bind_linear(m);  // linear peers: _linear.cpp
    void bind_population(nb::module_ &); bind_population(m);  // _population.cpp
}
