// homodiff._core, family part: thin binding of the arbitrary-order family
// (hd_ndiff_f64 and hd_ndiff_f32, core/include/homodiff/homodiff_family.h).
//
// No policy here (that is homodiff/_family.py): a FamilyBank holds one C
// state per channel, each with its own parameter set (a population of
// parameter sets is a bank of channels), and runs hd_ndiff_*_process_multi
// over C-contiguous arrays y (C, n) -> out (K, C, n), K = the largest
// order + 1 (rows past a channel's own order are left untouched), with the
// GIL released, optionally on several threads (channels split in contiguous
// ranges; each channel's recursion is independent, so the results do not
// depend on the thread count). FamilyBank runs the double flavour over float64
// arrays, FamilyBankF32 the float flavour over float32 arrays (one template).
//
// Parameters come as a float64 array (C, FIELDS): scheme, order, n_filter,
// h, alpha, theta, flags, r, k_0 ... k_7 (FIELDS = 8 + HD_MAX_STATES).
// Saved states are two arrays: reals (C, 2 * HD_MAX_STATES + 1) = z, w, gap
// and counts (C, 4 + HD_MAX_STATES) = started, steps, rejected, saturated,
// inside[]. Parameters and saved reals are float64 for both flavours (rounded
// to float by the f32 bank; a float widens exactly, so an f32 state saved and
// loaded again is bitwise the same).

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

extern "C" {
#include "homodiff/homodiff.h"
#include "homodiff/offline.h"
}

namespace nb = nanobind;

namespace {

constexpr size_t kFields = 8 + HD_MAX_STATES;
constexpr size_t kReals = 2 * HD_MAX_STATES + 1;
constexpr size_t kCounts = 4 + HD_MAX_STATES;

template <class T>
using CArr2T = nb::ndarray<const T, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
template <class T>
using CArr1T = nb::ndarray<const T, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
template <class T>
using OArr3T = nb::ndarray<T, nb::ndim<3>, nb::c_contig, nb::device::cpu>;
template <class T>
using OArr2T = nb::ndarray<T, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using CArr2 = CArr2T<double>;
using CArr1 = CArr1T<double>;
using OArr2 = OArr2T<double>;
using OU64 = nb::ndarray<uint64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using CU64 = nb::ndarray<const uint64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

// The family's C API of one flavour (homodiff_family.h), by its real type.
template <class T>
struct NFl;
#define HD_BIND_NFLAVOUR(T_, S_)                                                       \
    template <>                                                                        \
    struct NFl<T_> {                                                                   \
        using params = hd_nparams_##S_;                                                \
        using state = hd_ndiff_##S_;                                                   \
        static constexpr auto init = &hd_ndiff_##S_##_init;                            \
        static constexpr auto reset = &hd_ndiff_##S_##_reset;                          \
        static constexpr auto step = &hd_ndiff_##S_##_step;                            \
        static constexpr auto step_dt = &hd_ndiff_##S_##_step_dt;                      \
        static constexpr auto multi = &hd_ndiff_##S_##_process_multi;                  \
        static constexpr auto multi_dt = &hd_ndiff_##S_##_process_multi_dt;            \
        static constexpr auto offline = &hd_offline_ndiff_##S_##_backward;             \
    };
HD_BIND_NFLAVOUR(double, f64)
HD_BIND_NFLAVOUR(float, f32)
#undef HD_BIND_NFLAVOUR

[[noreturn]] void fail(int status, size_t channel) {
    throw nb::value_error((std::string(hd_strerror(static_cast<hd_status>(status))) +
                           " (parameter set " + std::to_string(channel) + ")")
                              .c_str());
}

template <class T>
typename NFl<T>::params params_of(const double *row) {
    typename NFl<T>::params p{};
    p.scheme = static_cast<hd_scheme>(static_cast<int>(row[0]));
    p.order = static_cast<unsigned>(row[1]);
    p.n_filter = static_cast<unsigned>(row[2]);
    p.h = static_cast<T>(row[3]);
    p.alpha = static_cast<T>(row[4]);
    p.theta = static_cast<T>(row[5]);
    p.flags = static_cast<int>(row[6]);
    p.r = static_cast<T>(row[7]);
    for (size_t i = 0; i < HD_MAX_STATES; ++i) p.gains[i] = static_cast<T>(row[8 + i]);
    return p;
}

// Status of hd_ndiff_*_init for one row, the integer fields checked first
// (a negative or fractional value is not a valid unsigned).
template <class T>
int check_row(const double *row) {
    for (int j : {0, 1, 2, 6}) {
        if (!(row[j] >= 0 && row[j] <= 1e6 && row[j] == std::floor(row[j])))
            return j == 0 ? HD_ERR_SCHEME : (j == 6 ? HD_ERR_FLAGS : HD_ERR_ORDER);
    }
    auto p = params_of<T>(row);
    typename NFl<T>::state tmp;
    return static_cast<int>(NFl<T>::init(&tmp, &p));
}

template <class T>
struct FamilyBank {
    using F = NFl<T>;
    using YArr = CArr2T<T>;
    using HArr = CArr1T<T>;
    using OArr = OArr3T<T>;
    using OArr2x = OArr2T<T>;
    std::vector<typename F::state> s;
    unsigned rows = 1;  // K = max order + 1

    size_t channels() const { return s.size(); }

    void check_y(const YArr &y) const {
        if (y.shape(0) != s.size())
            throw nb::value_error("y: first dimension must be the bank's channel count");
    }
    void check_out(const OArr &out, size_t n) const {
        if (out.shape(0) != rows || out.shape(1) != s.size() || out.shape(2) != n)
            throw nb::value_error("out: shape must be (max order + 1, channels, samples)");
    }

    int run(const T *y, const T *h, T *out, size_t n, int threads) {
        const size_t C = s.size();
        const ptrdiff_t cs = static_cast<ptrdiff_t>(n);
        auto part = [&](size_t c0, size_t c1, int *status) {
            T *ptr[HD_MAX_STATES] = {nullptr};
            for (unsigned j = 0; j < rows; ++j) ptr[j] = out + (j * C + c0) * n;
            *status = h ? F::multi_dt(&s[c0], c1 - c0, y + c0 * n, cs, 1, h, ptr, cs, 1, n)
                        : F::multi(&s[c0], c1 - c0, y + c0 * n, cs, 1, ptr, cs, 1, n);
        };
        size_t nt = static_cast<size_t>(std::max(1, threads));
        nt = std::min(nt, C == 0 ? size_t(1) : C);
        std::vector<int> st(nt, HD_OK);
        if (nt <= 1) {
            part(0, C, &st[0]);
        } else {
            std::vector<std::thread> pool;
            for (size_t t = 0; t < nt; ++t) {
                const size_t c0 = C * t / nt, c1 = C * (t + 1) / nt;
                pool.emplace_back(part, c0, c1, &st[t]);
            }
            for (auto &th : pool) th.join();
        }
        int last = HD_OK;
        for (int v : st)
            if (v != HD_OK) last = v;
        return last;
    }

    int process(const YArr &y, OArr out, int threads) {
        check_y(y);
        const size_t n = y.shape(1);
        check_out(out, n);
        nb::gil_scoped_release release;
        return run(y.data(), nullptr, out.data(), n, threads);
    }
    int process_dt(const YArr &y, const HArr &h, OArr out, int threads) {
        check_y(y);
        const size_t n = y.shape(1);
        if (h.shape(0) != n) throw nb::value_error("h: one period per sample");
        check_out(out, n);
        nb::gil_scoped_release release;
        return run(y.data(), h.data(), out.data(), n, threads);
    }
    // The offline backward pass fused with the combination (homodiff/offline.h),
    // as the seeds' banks' offline_backward: y (C, n) from its end, fwd (K, C, n)
    // <- mf F + mb R in place; every channel of the order rows - 1.
    int offline_backward(const YArr &y, const CArr2T<T> &mf, const CArr2T<T> &mb, OArr fwd) {
        check_y(y);
        const size_t n = y.shape(1), C = s.size();
        check_out(fwd, n);
        if (mf.shape(0) != rows || mf.shape(1) != rows || mb.shape(0) != rows ||
            mb.shape(1) != rows)
            throw nb::value_error("offline_backward: mf and mb must be (rows, rows)");
        if (C == 0 || n == 0) return HD_OK;
        T *ptr[HD_MAX_STATES] = {nullptr};
        for (unsigned j = 0; j < rows; ++j) ptr[j] = fwd.data() + j * C * n;
        const ptrdiff_t cs = static_cast<ptrdiff_t>(n);
        nb::gil_scoped_release release;
        return F::offline(s.data(), C, y.data(), cs, mf.data(), mb.data(), ptr, cs, n);
    }
    // One sample of every channel: y (C,), out (K, C).
    int step(const HArr &y, OArr2x out, double dt, bool use_dt) {
        const size_t C = s.size();
        if (y.shape(0) != C) throw nb::value_error("y: one value per channel");
        if (out.shape(0) != rows || out.shape(1) != C)
            throw nb::value_error("out: shape must be (max order + 1, channels)");
        int last = HD_OK;
        T v[HD_MAX_STATES];
        for (size_t c = 0; c < C; ++c) {
            const int st = use_dt ? F::step_dt(&s[c], y.data()[c], static_cast<T>(dt), v)
                                  : F::step(&s[c], y.data()[c], v);
            if (st != HD_OK) last = st;
            for (unsigned j = 0; j <= s[c].p.order; ++j) out.data()[j * C + c] = v[j];
        }
        return last;
    }
    void reset() {
        for (auto &x : s) F::reset(&x);
    }
    void dump(OArr2 reals, OU64 counts) const {
        const size_t C = s.size();
        if (reals.shape(0) != C || reals.shape(1) != kReals || counts.shape(0) != C ||
            counts.shape(1) != kCounts)
            throw nb::value_error("dump: reals (C, 2*MAX_STATES+1), counts (C, 4+MAX_STATES)");
        for (size_t c = 0; c < C; ++c) {
            double *r = reals.data() + c * kReals;
            uint64_t *k = counts.data() + c * kCounts;
            for (size_t i = 0; i < HD_MAX_STATES; ++i) {
                r[i] = s[c].z[i];
                r[HD_MAX_STATES + i] = s[c].w[i];
                k[4 + i] = s[c].diag.inside[i];
            }
            r[2 * HD_MAX_STATES] = s[c].gap;
            k[0] = static_cast<uint64_t>(s[c].started);
            k[1] = s[c].diag.steps;
            k[2] = s[c].diag.rejected;
            k[3] = s[c].diag.saturated;
        }
    }
    // Sets every channel from saved arrays; checks everything first and
    // changes nothing on a bad value.
    void load(const CArr2 &reals, const CU64 &counts) {
        const size_t C = s.size();
        if (reals.shape(0) != C || reals.shape(1) != kReals || counts.shape(0) != C ||
            counts.shape(1) != kCounts)
            throw nb::value_error("state: reals (C, 2*MAX_STATES+1), counts (C, 4+MAX_STATES)");
        for (size_t c = 0; c < C; ++c) {
            const double *r = reals.data() + c * kReals;
            for (size_t i = 0; i < kReals; ++i)  // finite once rounded to T
                if (!std::isfinite(static_cast<T>(r[i])))
                    throw nb::value_error("state: values must be finite");
            if (!(r[2 * HD_MAX_STATES] >= 0))
                throw nb::value_error("state: gap must be >= 0");
            if (counts.data()[c * kCounts] > 1)
                throw nb::value_error("state: started must be 0 or 1");
        }
        for (size_t c = 0; c < C; ++c) {
            const double *r = reals.data() + c * kReals;
            const uint64_t *k = counts.data() + c * kCounts;
            F::reset(&s[c]);
            for (size_t i = 0; i < HD_MAX_STATES; ++i) {
                s[c].z[i] = static_cast<T>(r[i]);
                s[c].w[i] = static_cast<T>(r[HD_MAX_STATES + i]);
                s[c].diag.inside[i] = k[4 + i];
            }
            s[c].gap = static_cast<T>(r[2 * HD_MAX_STATES]);
            s[c].started = static_cast<int>(k[0]);
            s[c].diag.steps = k[1];
            s[c].diag.rejected = k[2];
            s[c].diag.saturated = k[3];
        }
    }
};

template <class T>
FamilyBank<T> *new_family_bank(const CArr2 &params) {
    if (params.shape(1) != kFields)
        throw nb::value_error("params: shape must be (channels, FIELDS)");
    auto *b = new FamilyBank<T>();
    const size_t C = params.shape(0);
    b->s.resize(C);
    unsigned K = 1;
    for (size_t c = 0; c < C; ++c) {
        const double *row = params.data() + c * kFields;
        const int st = check_row<T>(row);
        if (st != HD_OK) {
            delete b;
            fail(st, c);
        }
        auto p = params_of<T>(row);
        NFl<T>::init(&b->s[c], &p);
        K = std::max(K, p.order + 1);
    }
    b->rows = K;
    return b;
}

template <class T>
void bind_family_bank(nb::module_ &m, const char *name, const char *doc) {
    using B = FamilyBank<T>;
    using HArr = typename B::HArr;
    using OArr2x = typename B::OArr2x;
    nb::class_<B>(m, name, doc)
        .def_prop_ro("channels", &B::channels)
        .def_prop_ro("rows", [](const B &b) { return b.rows; })
        .def("reset", &B::reset)
        .def("process", &B::process, nb::arg("y"), nb::arg("out").noconvert(),
             nb::arg("threads") = 1)
        .def("process_dt", &B::process_dt, nb::arg("y"), nb::arg("h"),
             nb::arg("out").noconvert(), nb::arg("threads") = 1)
        .def("step", [](B &b, const HArr &y, OArr2x out) { return b.step(y, out, 0, false); },
             nb::arg("y"), nb::arg("out").noconvert())
        .def("step_dt",
             [](B &b, const HArr &y, double dt, OArr2x out) { return b.step(y, out, dt, true); },
             nb::arg("y"), nb::arg("dt"), nb::arg("out").noconvert())
        .def("offline_backward", &B::offline_backward, nb::arg("y"), nb::arg("mf"),
             nb::arg("mb"), nb::arg("fwd").noconvert())
        .def("dump", &B::dump, nb::arg("reals").noconvert(), nb::arg("counts").noconvert())
        .def("load", &B::load, nb::arg("reals"), nb::arg("counts"));
}

}  // namespace

void bind_family(nb::module_ &m) {
    m.attr("MAX_ORDER") = HD_MAX_ORDER;
    m.attr("FAMILY_FIELDS") = kFields;
    m.attr("FAMILY_REALS") = kReals;
    m.attr("FAMILY_COUNTS") = kCounts;
    nb::dict st;
    st["ERR_SCHEME"] = static_cast<int>(HD_ERR_SCHEME);
    st["ERR_ORDER"] = static_cast<int>(HD_ERR_ORDER);
    st["ERR_GAINS"] = static_cast<int>(HD_ERR_GAINS);
    st["ERR_FLAGS"] = static_cast<int>(HD_ERR_FLAGS);
    st["ERR_RATE"] = static_cast<int>(HD_ERR_RATE);
    m.attr("FAMILY_STATUS") = st;

    m.def("scheme_from_name",
          [](const std::string &name) -> int {
              hd_scheme s;
              const hd_status r = hd_scheme_from_name(name.c_str(), &s);
              return r == HD_OK ? static_cast<int>(s) : static_cast<int>(r);
          },
          nb::arg("name"), "hd_scheme_from_name: the scheme value, or ERR_SCHEME (< 0).");
    m.def("scheme_name",
          [](int s) -> nb::object {
              const char *n = hd_scheme_name(static_cast<hd_scheme>(s));
              if (!n) return nb::none();
              return nb::str(n);
          },
          nb::arg("scheme"));
    m.def("levant_gains",
          [](unsigned order) {
              double k[HD_MAX_STATES];
              const hd_status s = hd_levant_gains(order, k);
              if (s != HD_OK) fail(s, 0);
              return std::vector<double>(k, k + order + 1);
          },
          nb::arg("order"), "hd_levant_gains: kappa_0 ... kappa_n.");
    m.def("sihd_weights",
          [](unsigned order, double theta) {
              double c[HD_MAX_STATES];
              const hd_status s = hd_sihd_weights(order, theta, c);
              if (s != HD_OK) fail(s, 0);
              return std::vector<double>(c, c + order + 1);
          },
          nb::arg("order"), nb::arg("theta"), "hd_sihd_weights: c_0 ... c_n.");
    m.def("pole_gains",
          [](unsigned order, double delta) {
              double g[HD_MAX_STATES];
              const hd_status s = hd_pole_gains(order, delta, g);
              if (s != HD_OK) fail(s, 0);
              return std::vector<double>(g, g + order + 1);
          },
          nb::arg("order"), nb::arg("delta"), "hd_pole_gains: gamma_0 ... gamma_n.");
    m.def("family_check",
          [](const CArr1 &row) {
              if (row.shape(0) != kFields) throw nb::value_error("row: FIELDS values");
              return check_row<double>(row.data());
          },
          nb::arg("row"), "Status of hd_ndiff_f64_init for one parameter row.");

    m.def("family_check_f32",
          [](const CArr1 &row) {
              if (row.shape(0) != kFields) throw nb::value_error("row: FIELDS values");
              return check_row<float>(row.data());
          },
          nb::arg("row"), "Status of hd_ndiff_f32_init for one row rounded to float.");
    bind_family_bank<double>(m, "FamilyBank", "One hd_ndiff_f64 state per channel.");
    m.def("new_family_bank", &new_family_bank<double>, nb::arg("params"),
          nb::rv_policy::take_ownership);
    bind_family_bank<float>(m, "FamilyBankF32",
                            "One hd_ndiff_f32 state per channel (float32 arrays).");
    m.def("new_family_bank_f32", &new_family_bank<float>, nb::arg("params"),
          nb::rv_policy::take_ownership,
          "A bank of hd_ndiff_f32 states from float64 parameter rows (rounded to float).");
}
