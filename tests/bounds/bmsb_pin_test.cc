// Pins of the BMSB certificate (bounds/bmsb.h, assump:bmsb), bit for bit: every number
// below was recorded from bounds/bmsb.cc before the fast search of issue 29 (item 3)
// was added, so that a change of the arithmetic that moves any certificate by one ulp
// shows here. The fast search must give the same certificates: the selection pinned at
// the end is plant3x2 (bench/plants/) with [bmsb] certify = true, whose search
// evaluates ~1100 certificates.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include <catch2/catch.hpp>

#include "bounds/bmsb.h"
#include "bounds/bmsb_select.h"
#include "bounds/quantities.h"
#include "lib/plant_source.h"

namespace boundcheck::bounds {
namespace bmsb_pin_test {
namespace {

struct PinInput {
  int k;
  double gamma_x, gamma_u, lambda_min_Sigma_W;
  int m;
  double C, D;
  int kappa;
  bool count_block_starts, unimodal_shift;
};
struct PinOutput {
  double p, p_upper, error_accounted, max_error_accounted, b_lo, b_hi, min_cell_width;
  int cells, converged;
};
struct Pin {
  PinInput in;
  PinOutput out;
};

// Recorded with the code of commit 7479ac5 (printf %a).
const Pin kPins[] = {
    {{3, 0x1.29db7a740631dp-13, 0x1.b7a66d4c58122p-4, 0x1.47ae147ae147bp-7, 2, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+1, 2, false, false}, {0x1.523708eac0f7p-2, 0x1.52c1bb09799bep-2, 0x1.014p-43, 0x1.82be1p-31, 0x1.921d1fcdec784p-7, 0x1.92155f7a3667ep-6, 0x1.921fb54442d18p-13, 71, 1}},
    {{2, 0x1.1dc63464cd544p-13, 0x1.4da9934a88daep-3, 0x1.47ae147ae147bp-7, 2, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+1, 2, false, false}, {0x1.fb507e75a2554p-3, 0x1.fbe8157f8843fp-3, 0x1.01p-44, 0x1.276b1dp-29, 0x0p+0, 0x1.921fb49ee4ea6p-12, 0x1.921fb54442d18p-13, 71, 1}},
    {{8, 0x1.25bcb69b8618fp-14, 0x1.1cc421f057e4bp-5, 0x1.47ae147ae147bp-7, 2, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+1, 2, false, false}, {0x1.bdf76bf846756p-2, 0x1.bedbbd5da9c01p-2, 0x1.c1cp-44, 0x1.24cf6bp-33, 0x0p+0, 0x1.921fb51aeb57bp-13, 0x1.921fb54442d18p-13, 71, 1}},
    {{4, 0x1.89374bc6a7efap-9, 0x1.999999999999ap-3, 0x1.47ae147ae147bp-7, 2, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+1, 2, false, false}, {0x1.5c0aa6e9c36e9p-3, 0x1.5d24cd76d92b2p-3, 0x1.012p-43, 0x1.d507e4bp-27, 0x1.14685db42c17ep-5, 0x1.1aafecb46ffa6p-5, 0x1.921fb54442dp-11, 70, 1}},
    {{2, 0x1.999999999999ap-5, 0x1.999999999999ap-4, 0x1.47ae147ae147bp-7, 2, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+1, 2, false, false}, {0x1.690c4417b167p-15, 0x1.69bba5b85e14ep-15, 0x1.a91d1f0aab8p-26, 0x1.ab115394768p-26, 0x1.0630c4144ade7p-3, 0x1.063d3a97e6265p-3, 0x1.921fb54442p-16, 74, 1}},
    {{5, 0x1.47ae147ae147bp-6, 0x1.3333333333333p-2, 0x1.47ae147ae147bp-7, 2, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+1, 2, true, false}, {0x1.27253a1a98382p-4, 0x1.278368e07ad28p-4, 0x1.013p-43, 0x1.4976f1f33p-25, 0x1.e212104f686e5p-1, 0x1.e6288ec48e112p-1, 0x1.921fb54442dp-6, 64, 1}},
    {{3, 0x1.47ae147ae147bp-7, 0x1.999999999999ap-5, 0x1.47ae147ae147bp-7, 2, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+1, 3, true, true}, {0x1.cef253377b925p-2, 0x1.d10acbd0ab4d5p-2, 0x1.7f54c72aaaaaap-25, 0x1.e64af13d55555p-25, 0x1.92155f7a3667ep-6, 0x1.ab354b1504fcap-6, 0x1.921fb54442dp-12, 82, 1}},
    {{3, 0x1.3333333333333p-2, 0x1.999999999999ap-3, 0x1p+0, 3, 0x1.999999999999ap-2, 0x1.3333333333333p-1, 2, false, false}, {0x1.3791cda67eb06p-4, 0x1.38c975d5fe79ep-4, 0x1.1a8b51f8p-25, 0x1.1e23a5bd55555p-25, 0x1.bb249a0b6c40cp-1, 0x1.bb892d5d5dad5p-1, 0x1.921fb54442cp-10, 70, 1}},
    {{2, 0x1.999999999999ap-4, 0x1.999999999999ap-4, 0x1p+0, 3, 0x1.999999999999ap-2, 0x1.3333333333333p-1, 2, false, true}, {0x1.942a2cccd4779p-2, 0x1.9618fb78132f5p-2, 0x1.791456cb8p-25, 0x1.a946330b8p-25, 0x1.294062ed59f05p-2, 0x1.4135c94176602p-2, 0x1.921fb54442dp-8, 68, 1}},
    {{4, 0x1.a36e2eb1c432dp-14, 0x1.8f5c28f5c28f6p-2, 0x1.47ae147ae147bp-7, 2, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+1, 2, false, false}, {0x1.35b22157d416ap-9, 0x1.35c1b7e77ff17p-9, 0x1.012ep-43, 0x1.201198b4bp-25, 0x1.2d52092ce19f6p-4, 0x1.917a6bc29b42cp-4, 0x1.921fb54442dp-6, 64, 1}},
    {{3, 0x1.999999999999ap-3, 0x1.3333333333333p-3, 0x1p-2, 4, 0x1p-1, 0x1p+0, 1, false, false}, {0x1.72d8403dc504ap-5, 0x1.747b4a801ff3p-5, 0x1.1c4f240955555p-25, 0x1.1d439358aaaaap-25, 0x1.168c37c025765p-1, 0x1.1734d63dedb49p-1, 0x1.921fb54442cp-11, 79, 1}},
    {{2, 0x1.999999999999ap-4, 0x1.999999999999ap-4, 0x1p+0, 1, 0x1.999999999999ap-2, 0x1.3333333333333p-1, 2, false, false}, {0x1.968772364c38ep-3, 0x1.9826ff5c26405p-3, 0x1.95cp-44, 0x1.2eep-41, 0x1.f19f97b215f1ap-3, 0x1.04fb80e37fdaep-2, 0x1.921fb54442dp-7, 65, 1}},
    {{3, 0x1.0624dd2f1a9fcp-10, 0x1.999999999999ap-3, 0x1.47ae147ae147bp-7, 1, 0x1.999999999999ap-2, 0x1.0a3d70a3d70a4p+1, 2, true, false}, {0x1.fffc548f93dedp-3, 0x1.ffffa8ad125acp-3, 0x1.012p-43, 0x1.432aaaaaaaaaap-43, 0x1.1c73b39ae68c8p-1, 0x1.26d054cdd12dfp-1, 0x1.921fb54442dp-6, 64, 1}},
};

// The grid of the hash below (printf %a of 1e-3 10^(0.35 i), 1e-3 10^(0.33 j) (j > 0), 0.01 +
// 0.037 l^2 and 1.01 i / 200): literals, so that the grid is the same whatever the compiler.
const double kAlphas[] = {
    0x1.0624dd2f1a9fcp-10, 0x1.256f0426685a7p-9, 0x1.487543c6a9254p-8, 0x1.6fa9bad56bdb3p-7,
    0x1.9b8c272fbe6dep-6, 0x1.ccab8602d2697p-5, 0x1.01d3f2d9684ccp-3, 0x1.209a37aef444dp-2,
    0x1.430cd74f6d476p-1, 0x1.699c0f7e86e0ep+0, 0x1.94c583ada5b53p+1, 0x1.c515d65a2d667p+2,
};
const double kBetas[] = {
    0x0p+0, 0x1.183a1a824ddp-9, 0x1.2b8eac4201a0fp-8, 0x1.40389985ae9d7p-7,
    0x1.564f6e625a82ep-6, 0x1.6dec56bfd58e9p-5, 0x1.872a3b07d0b48p-4, 0x1.a225decf7c7edp-3,
    0x1.befe019ea1858p-2, 0x1.ddd381f98c818p-1, 0x1.fec982d5bb8b5p+0, 0x1.1102c9d1fd9b1p+2,
};
const double kRs[] = {
    0x1.47ae147ae147bp-7, 0x1.810624dd2f1aap-5, 0x1.4395810624dd3p-3, 0x1.5f3b645a1cacp-2,
    0x1.34395810624ddp-1, 0x1.deb851eb851ecp-1, 0x1.578d4fdf3b645p+0, 0x1.d2b020c49ba5ep+0,
    0x1.30624dd2f1aap+1, 0x1.80e5604189375p+1, 0x1.dae147ae147afp+1, 0x1.1f2b020c49ba7p+2,
};
const double kRhos[] = {
    0x0p+0, 0x1.4af4f0d844d01p-8, 0x1.4af4f0d844d01p-7, 0x1.f06f694467382p-7,
    0x1.4af4f0d844d01p-6, 0x1.9db22d0e56042p-6, 0x1.f06f694467382p-6, 0x1.219652bd3c362p-5,
    0x1.4af4f0d844d01p-5, 0x1.74538ef34d6a1p-5, 0x1.9db22d0e56042p-5, 0x1.c710cb295e9e2p-5,
    0x1.f06f694467382p-5, 0x1.0ce703afb7e91p-4, 0x1.219652bd3c362p-4, 0x1.3645a1cac0831p-4,
    0x1.4af4f0d844d01p-4, 0x1.5fa43fe5c91d2p-4, 0x1.74538ef34d6a1p-4, 0x1.8902de00d1b72p-4,
    0x1.9db22d0e56042p-4, 0x1.b2617c1bda511p-4, 0x1.c710cb295e9e2p-4, 0x1.dbc01a36e2eb2p-4,
    0x1.f06f694467382p-4, 0x1.028f5c28f5c29p-3, 0x1.0ce703afb7e91p-3, 0x1.173eab367a0f9p-3,
    0x1.219652bd3c362p-3, 0x1.2bedfa43fe5c9p-3, 0x1.3645a1cac0831p-3, 0x1.409d495182a99p-3,
    0x1.4af4f0d844d01p-3, 0x1.554c985f06f6ap-3, 0x1.5fa43fe5c91d2p-3, 0x1.69fbe76c8b439p-3,
    0x1.74538ef34d6a1p-3, 0x1.7eab367a0f909p-3, 0x1.8902de00d1b72p-3, 0x1.935a858793ddap-3,
    0x1.9db22d0e56042p-3, 0x1.a809d495182a9p-3, 0x1.b2617c1bda511p-3, 0x1.bcb923a29c77ap-3,
    0x1.c710cb295e9e2p-3, 0x1.d16872b020c4ap-3, 0x1.dbc01a36e2eb2p-3, 0x1.e617c1bda5119p-3,
    0x1.f06f694467382p-3, 0x1.fac710cb295eap-3, 0x1.028f5c28f5c29p-2, 0x1.07bb2fec56d5dp-2,
    0x1.0ce703afb7e91p-2, 0x1.1212d77318fc5p-2, 0x1.173eab367a0f9p-2, 0x1.1c6a7ef9db22ep-2,
    0x1.219652bd3c362p-2, 0x1.26c226809d495p-2, 0x1.2bedfa43fe5c9p-2, 0x1.3119ce075f6fdp-2,
    0x1.3645a1cac0831p-2, 0x1.3b71758e21965p-2, 0x1.409d495182a99p-2, 0x1.45c91d14e3bcdp-2,
    0x1.4af4f0d844d01p-2, 0x1.5020c49ba5e36p-2, 0x1.554c985f06f6ap-2, 0x1.5a786c226809ep-2,
    0x1.5fa43fe5c91d2p-2, 0x1.64d013a92a305p-2, 0x1.69fbe76c8b439p-2, 0x1.6f27bb2fec56dp-2,
    0x1.74538ef34d6a1p-2, 0x1.797f62b6ae7d5p-2, 0x1.7eab367a0f909p-2, 0x1.83d70a3d70a3ep-2,
    0x1.8902de00d1b72p-2, 0x1.8e2eb1c432ca6p-2, 0x1.935a858793ddap-2, 0x1.9886594af4f0ep-2,
    0x1.9db22d0e56042p-2, 0x1.a2de00d1b7176p-2, 0x1.a809d495182a9p-2, 0x1.ad35a858793ddp-2,
    0x1.b2617c1bda511p-2, 0x1.b78d4fdf3b645p-2, 0x1.bcb923a29c77ap-2, 0x1.c1e4f765fd8aep-2,
    0x1.c710cb295e9e2p-2, 0x1.cc3c9eecbfb16p-2, 0x1.d16872b020c4ap-2, 0x1.d694467381d7ep-2,
    0x1.dbc01a36e2eb2p-2, 0x1.e0ebedfa43fe6p-2, 0x1.e617c1bda5119p-2, 0x1.eb4395810624dp-2,
    0x1.f06f694467382p-2, 0x1.f59b3d07c84b6p-2, 0x1.fac710cb295eap-2, 0x1.fff2e48e8a71ep-2,
    0x1.028f5c28f5c29p-1, 0x1.0525460aa64c3p-1, 0x1.07bb2fec56d5dp-1, 0x1.0a5119ce075f7p-1,
    0x1.0ce703afb7e91p-1, 0x1.0f7ced916872bp-1, 0x1.1212d77318fc5p-1, 0x1.14a8c154c985fp-1,
    0x1.173eab367a0f9p-1, 0x1.19d495182a993p-1, 0x1.1c6a7ef9db22ep-1, 0x1.1f0068db8bac8p-1,
    0x1.219652bd3c362p-1, 0x1.242c3c9eecbfbp-1, 0x1.26c226809d495p-1, 0x1.295810624dd2fp-1,
    0x1.2bedfa43fe5c9p-1, 0x1.2e83e425aee63p-1, 0x1.3119ce075f6fdp-1, 0x1.33afb7e90ff97p-1,
    0x1.3645a1cac0831p-1, 0x1.38db8bac710cbp-1, 0x1.3b71758e21965p-1, 0x1.3e075f6fd21ffp-1,
    0x1.409d495182a99p-1, 0x1.4333333333333p-1, 0x1.45c91d14e3bcdp-1, 0x1.485f06f694467p-1,
    0x1.4af4f0d844d01p-1, 0x1.4d8adab9f559bp-1, 0x1.5020c49ba5e36p-1, 0x1.52b6ae7d566dp-1,
    0x1.554c985f06f6ap-1, 0x1.57e28240b7804p-1, 0x1.5a786c226809ep-1, 0x1.5d0e560418938p-1,
    0x1.5fa43fe5c91d2p-1, 0x1.623a29c779a6cp-1, 0x1.64d013a92a305p-1, 0x1.6765fd8adab9fp-1,
    0x1.69fbe76c8b439p-1, 0x1.6c91d14e3bcd3p-1, 0x1.6f27bb2fec56dp-1, 0x1.71bda5119ce07p-1,
    0x1.74538ef34d6a1p-1, 0x1.76e978d4fdf3bp-1, 0x1.797f62b6ae7d5p-1, 0x1.7c154c985f06fp-1,
    0x1.7eab367a0f909p-1, 0x1.8141205bc01a3p-1, 0x1.83d70a3d70a3ep-1, 0x1.866cf41f212d8p-1,
    0x1.8902de00d1b72p-1, 0x1.8b98c7e28240cp-1, 0x1.8e2eb1c432ca6p-1, 0x1.90c49ba5e354p-1,
    0x1.935a858793ddap-1, 0x1.95f06f6944674p-1, 0x1.9886594af4f0ep-1, 0x1.9b1c432ca57a8p-1,
    0x1.9db22d0e56042p-1, 0x1.a04816f0068dcp-1, 0x1.a2de00d1b7176p-1, 0x1.a573eab367a0fp-1,
    0x1.a809d495182a9p-1, 0x1.aa9fbe76c8b43p-1, 0x1.ad35a858793ddp-1, 0x1.afcb923a29c77p-1,
    0x1.b2617c1bda511p-1, 0x1.b4f765fd8adabp-1, 0x1.b78d4fdf3b645p-1, 0x1.ba2339c0ebeep-1,
    0x1.bcb923a29c77ap-1, 0x1.bf4f0d844d014p-1, 0x1.c1e4f765fd8aep-1, 0x1.c47ae147ae148p-1,
    0x1.c710cb295e9e2p-1, 0x1.c9a6b50b0f27cp-1, 0x1.cc3c9eecbfb16p-1, 0x1.ced288ce703bp-1,
    0x1.d16872b020c4ap-1, 0x1.d3fe5c91d14e4p-1, 0x1.d694467381d7ep-1, 0x1.d92a305532618p-1,
    0x1.dbc01a36e2eb2p-1, 0x1.de5604189374cp-1, 0x1.e0ebedfa43fe6p-1, 0x1.e381d7dbf488p-1,
    0x1.e617c1bda5119p-1, 0x1.e8adab9f559b3p-1, 0x1.eb4395810624dp-1, 0x1.edd97f62b6ae8p-1,
    0x1.f06f694467382p-1, 0x1.f305532617c1cp-1, 0x1.f59b3d07c84b6p-1, 0x1.f83126e978d5p-1,
    0x1.fac710cb295eap-1, 0x1.fd5cfaacd9e84p-1, 0x1.fff2e48e8a71ep-1, 0x1.014467381d7dcp+0,
    0x1.028f5c28f5c29p+0,
};

std::uint64_t Mix(std::uint64_t h, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  for (int i = 0; i < 8; ++i) {
    h ^= (bits >> (8 * i)) & 0xffU;
    h *= 0x100000001b3ULL;
  }
  return h;
}

// The pins are the bits of the GCC build that writes the committed reports (GCC 12, its
// FMA contraction). The clang build under the sanitizers (scripts/fuzz.sh --tests) contracts
// other products, so its floating-point results may differ in the last bits: there the
// numbers are compared to a relative 1e-9 (a defect that changes a certificate moves it far
// more; the accounted error bounds within a factor 2, below) and the hash of every tail's
// bits is not compared.
#if defined(__clang__)
constexpr bool kPinnedBits = false;
#else
constexpr bool kPinnedBits = true;
#endif

bool Pinned(double got, double want) {
  if (kPinnedBits) return got == want;
  return got == want || std::abs(got - want) <= 1e-9 * std::max(std::abs(got), std::abs(want));
}

// The rounding-error bounds a certificate accounts (about 1e-8 here) count the roundings of
// the evaluation order itself, which the other compiler's contractions change: in the clang
// build they must stay of the pinned size (within a factor 2), while p and its bracket,
// which carry the certificate, are held to 1e-9 above.
bool PinnedErrorBound(double got, double want) {
  if (kPinnedBits || got == want) return got == want;
  return got > 0.0 && want > 0.0 && got <= 2.0 * want && want <= 2.0 * got;
}

}  // namespace

TEST_CASE("BmsbCertificatesArePinnedBitForBit", "[assump:bmsb]") {
  for (const Pin& pin : kPins) {
    const PinInput& c = pin.in;
    BmsbCertifyOptions options;
    options.count_block_starts = c.count_block_starts;
    options.unimodal_shift = c.unimodal_shift;
    const BmsbCertificate r =
        CertifyBmsb(c.k, c.gamma_x, c.gamma_u, c.lambda_min_Sigma_W, c.m, c.C, c.D, c.kappa, options);
    INFO("k = " << c.k << ", gamma_x = " << c.gamma_x << ", gamma_u = " << c.gamma_u << ", m = " << c.m);
    CHECK(Pinned(r.p, pin.out.p));
    CHECK(Pinned(r.p_upper, pin.out.p_upper));
    CHECK(PinnedErrorBound(r.error_accounted, pin.out.error_accounted));
    CHECK(PinnedErrorBound(r.max_error_accounted, pin.out.max_error_accounted));
    CHECK(Pinned(r.b_lo, pin.out.b_lo));
    CHECK(Pinned(r.b_hi, pin.out.b_hi));
    CHECK(Pinned(r.min_cell_width, pin.out.min_cell_width));
    CHECK(r.cells == pin.out.cells);
    CHECK(static_cast<int>(r.converged) == pin.out.converged);
  }
}

TEST_CASE("BmsbTailEnclosuresArePinnedBitForBit", "[assump:bmsb]") {
  // A hash of the bits of GaussianPlusBallTail on a 12^3 grid of (alpha, beta, r) and of
  // BallProjectionTail on 201 points, per m (FNV-1a over the bytes; the grid: kAlphas...).
  const std::pair<int, std::uint64_t> kHashes[] = {
      {1, 0x0ea423057994887fULL},
      {2, 0xfa7220e74eab6b64ULL},
      {3, 0x18e6d441f1242d9fULL},
      {5, 0xcd9e28f913820e67ULL},
  };
  for (const auto& [m, want] : kHashes) {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (double alpha : kAlphas) {
      for (double beta : kBetas) {
        for (double r : kRs) {
          const ProbabilityEnclosure e = GaussianPlusBallTail(alpha, beta, r, m);
          h = Mix(Mix(h, e.lower), e.upper);
        }
      }
    }
    for (double rho : kRhos) h = Mix(h, BallProjectionTail(rho, m));
    INFO("m = " << m);
    if (kPinnedBits) {
      CHECK(h == want);
    } else {
      WARN("m = " << m << ": the tails' bits are pinned for the GCC build only (not compared)");
    }
  }
}

TEST_CASE("TheCertifiedSelectionOfPlant3x2IsPinned", "[assump:bmsb]") {
  // bench/plants/plant3x2.toml with [bmsb] certify = true: the search's choice, as
  // `boundcheck bounds --json` printed it before the fast search (17 digits: exact).
  const Problem problem = LoadPlant(std::string(BOUNDCHECK_SOURCE_DIR) + "/bench/plants/plant3x2.toml",
                                    {"bmsb.certify=true"});
  const Quantities q = ComputeQuantities(problem, {.certified_alternative = false, .design_queries = false});
  REQUIRE(q.bmsb_selection.has_value());
  const BmsbSelection& sel = *q.bmsb_selection;
  CHECK(sel.certificate.k == 3);
  CHECK(sel.certificate.gamma_x == 0.00014202944623844467);
  CHECK(sel.certificate.gamma_u == 0.10733645147911777);
  CHECK(sel.certificate.p == 0.3302880662233667);
  CHECK(sel.certificate.p_upper == 0.3308171486409285);
  CHECK(sel.certificate.error_accounted == 1.142419492339286e-13);
  CHECK(sel.certificate.cells == 71);
  CHECK(sel.target_value == 105107.0);
  CHECK(sel.search.evaluations == 1126);
  CHECK(sel.search.finite_evaluations == 1105);
  const double want_p[] = {0.2477121238373835, 0.3302880662233667, 0.3715795283029148,
                           0.39635702393581695, 0.412875648585056, 0.4246765858413267,
                           0.43551415160037743};
  const double want_target[] = {126371.0, 105107.0, 111071.0, 122818.0, 136814.0, 152013.0, 168088.0};
  REQUIRE(sel.search.per_k.size() == 7);
  for (int i = 0; i < 7; ++i) {
    CHECK(sel.search.per_k[i].p == want_p[i]);
    CHECK(sel.search.per_k[i].target_value == want_target[i]);
  }
}

}  // namespace bmsb_pin_test
}  // namespace boundcheck::bounds
