// erfcx(x) = exp(x^2) erfc(x) and erfc(x) for x >= 0, inline, for the GMM's ray integrals
// (tree/integrals.cpp: every Gaussian a ray meets costs one or two of them, where libcerf's
// erfcx and libm's erfc took a fifth of a render; docs/method.md §10.2). For x <= 50 a Chebyshev
// table in y = 4 / (4 + x), where erfcx is smooth: 64 intervals of y, degree 7 (fitted at 40
// digits by erfcx_table.py beside this file, whose output the table is: worst fit error 1.1e-16
// relative); above 50 the five-term continued fraction of S. G. Johnson's Faddeeva package
// (below 4e-17 relative there); above 5e7 its first term. Within a few ulps of the definition
// (Erfcx.MatchesTheDefinition); plain arithmetic, so the same bytes on every run.
#pragma once
#include <algorithm>
#include <limits>

#include "util/fast_exp.h"

namespace vp {

namespace detail {
inline constexpr double kErfcxChebyshev[64][8] = {
    // {c0, c1, ..., c7} of interval k: erfcx = sum c_i t^i, y = (k + (t + 1) / 2) / 64
    {0x1.232397856f584p-10, 0x1.256e29e9f6215p-10, 0x1.27855168cf45ap-17, 0x1.202a1d16984a6p-24,
     0x1.0f2c71326302cp-31, 0x1.ea8bb7795aceap-39, 0x1.a849e804b1d21p-46, 0x1.5c79b9cbf5f38p-53},
    {0x1.bbb05257e0279p-9, 0x1.2ee17065afbb6p-10, 0x1.356f6d46ffd72p-17, 0x1.31ba6cc12ee33p-24,
     0x1.2322df1967135p-31, 0x1.0a15267d3a794p-38, 0x1.d04ecd1132000p-46, 0x1.7fe21d45979b1p-53},
    {0x1.77bd72f7f8ca3p-8, 0x1.38c7672fad3fcp-10, 0x1.4433fe82a7cabp-17, 0x1.44978b5b4dd10p-24,
     0x1.38ccdf99618f4p-31, 0x1.20dcaa5b1cc72p-38, 0x1.fc66d37e7d878p-46, 0x1.a70be69fd30aap-53},
    {0x1.0b59ed7a9e75bp-7, 0x1.4327221744c38p-10, 0x1.53e34731b8e2bp-17, 0x1.58ddf7a4e010bp-24,
     0x1.5053d0eeee607p-31, 0x1.39cfd86310d48p-38, 0x1.16804f057db7fp-45, 0x1.d25ce903caab9p-53},
    {0x1.5d7d12144b23ap-7, 0x1.4e083c7ea49dcp-10, 0x1.648eef6263ec1p-17, 0x1.6eace783eb5c0p-24,
     0x1.69e54bcefa19dp-31, 0x1.5527961d9d868p-38, 0x1.314b3e7ed6516p-45, 0x1.01227d378b945p-52},
    {0x1.b26981cbc8b84p-7, 0x1.5972e51142d24p-10, 0x1.764a2754cb90bp-17, 0x1.86268f32c5ca2p-24,
     0x1.85b396264f45bp-31, 0x1.7322d06b75172p-38, 0x1.4ed7c8891ec0cp-45, 0x1.1b9f5b19f8fd8p-52},
    {0x1.05215b4580342p-6, 0x1.656fea99e867dp-10, 0x1.8929cd37614f3p-17, 0x1.9f706ff8f2a1dp-24,
     0x1.a3f621de0ef73p-31, 0x1.94071c84f45a0p-38, 0x1.6f7081e166d48p-45, 0x1.38e8205341bd5p-52},
    {0x1.329739b32504cp-6, 0x1.7208ca15e448cp-10, 0x1.9d4496c5123eep-17, 0x1.bab3af3800798p-24,
     0x1.c4ea18c9d8d11p-31, 0x1.b821681d38695p-38, 0x1.9367aa7022d9ep-45, 0x1.594604334b491p-52},
    {0x1.61aa7907c3e59p-6, 0x1.7f47be2611612p-10, 0x1.b2b33f2e49c97p-17, 0x1.d81d76a8aeea9p-24,
     0x1.e8d2f6f858974p-31, 0x1.dfc6b9a60a547p-38, 0x1.bb17de7d4c643p-45, 0x1.7d08c06e09c11p-52},
    {0x1.92708a2a7ba27p-6, 0x1.8d37d001ce6d0p-10, 0x1.c990b9c09b885p-17, 0x1.f7df5eb8ca36bp-24,
     0x1.07fd9a5934645p-30, 0x1.05aa80d46d7c5p-37, 0x1.e6e4d1c8e8e7ep-45, 0x1.a486e846300d9p-52},
    {0x1.c5004d088e36ap-6, 0x1.9be4ea13d2d61p-10, 0x1.e1fa69cca98c1p-17, 0x1.0d17f207c1f5ep-23,
     0x1.1d5a80c3bd484p-30, 0x1.1d99ff0c7dd09p-37, 0x1.0b9e09d936c50p-44, 0x1.d01e3674cffc3p-52},
    {0x1.f9722dfdd4d62p-6, 0x1.ab5bec6cfb23bp-10, 0x1.fc106056a7577p-17, 0x1.1fa574aa4248dp-23,
     0x1.34ad88eb70e12p-30, 0x1.37eb18356a111p-37, 0x1.264aed9c5e369p-44, 0x1.0019e709bf905p-51},
    {0x1.17f022f5b7ef6p-5, 0x1.bbaac33dc1416p-10, 0x1.0bfad015dc36ap-16, 0x1.33b92336b28f6p-23,
     0x1.4e28c02a2503ep-30, 0x1.54dcf38cd063fp-37, 0x1.43baec961cc15p-44, 0x1.1a9a351f36d51p-51},
    {0x1.34333ea06b156p-5, 0x1.cce07f8c2207fp-10, 0x1.1ae83482b3355p-16, 0x1.4977333ec22eap-23,
     0x1.6a036288933bdp-30, 0x1.74b52d8be411dp-37, 0x1.643607362c6fbp-44, 0x1.37ca3bc95566ep-51},
    {0x1.519159213b560p-5, 0x1.df0d72613b203p-10, 0x1.2ae5453a476c5p-16, 0x1.61077b0685cdbp-23,
     0x1.887a61ce371e5p-30, 0x1.97c070b5cf351p-37, 0x1.880ad1bd1d48dp-44, 0x1.57e809100018cp-51},
    {0x1.701a7170740f7p-5, 0x1.f2434aaffbd1cp-10, 0x1.3c08dfaf3ce2ap-16, 0x1.7a95d16a92ffbp-23,
     0x1.a9d0f8e631246p-30, 0x1.be53187900b03p-37, 0x1.af8edf059e637p-44, 0x1.7b3570f201069p-51},
    {0x1.8fdfad3e1b2dap-5, 0x1.034a9b1e71055p-9, 0x1.4e6c0974a4bd8p-16, 0x1.965277644a001p-23,
     0x1.ce514c611ffe8p-30, 0x1.e8c9ddf424d86p-37, 0x1.db1f284d42648p-44, 0x1.a1f7e7ba8450cp-51},
    {0x1.b0f371fc26e16p-5, 0x1.0e0c02eafa2bbp-9, 0x1.622a27e44f368p-16, 0x1.b4728c0439652p-23,
     0x1.f64d18d6349e2p-30, 0x1.0bc5471d9ede6p-36, 0x1.059037d0796dbp-43, 0x1.cc7845185968ep-51},
    {0x1.d3698048f39f0p-5, 0x1.19712a990169cp-9, 0x1.77613d780c018p-16, 0x1.d5308bc661794p-23,
     0x1.110f37edd56bcp-29, 0x1.258264be23fe4p-36, 0x1.1fffcd1934eb5p-43, 0x1.fb026c8a0f27cp-51},
    {0x1.f75711f75f73ep-5, 0x1.25865b6b5e98ap-9, 0x1.8e322d639e10fp-16, 0x1.f8ccdc2f2d0f9p-23,
     0x1.2914421fcbfebp-29, 0x1.41d9650e6c070p-36, 0x1.3d18ffbdfa361p-43, 0x1.16f26bd9a05aep-50},
    {0x1.0e697d7c18b61p-4, 0x1.3258f23731920p-9, 0x1.a6c1060896968p-16, 0x1.0fc73254f2536p-22,
     0x1.436c430a7b371p-29, 0x1.610d194d93009p-36, 0x1.5d1ad4dcadf1ap-43, 0x1.32b7ffa6e98aap-50},
    {0x1.21fae6b7a7514p-4, 0x1.3ff779ffe30a2p-9, 0x1.c13552e92894bp-16, 0x1.24e19ad4e5e9dp-22,
     0x1.60534786a41b6p-29, 0x1.83667052b2042p-36, 0x1.8048c1f1ca35ep-43, 0x1.50facfd5333e8p-50},
    {0x1.366d00a35f4b0p-4, 0x1.4e71c94302b9fp-9, 0x1.ddba76cb3d9b2p-16, 0x1.3be09f8ac96b3p-22,
     0x1.800b4fba3a774p-29, 0x1.a934e1bd54479p-36, 0x1.a6eab886589cbp-43, 0x1.71e3eb0d1b18bp-50},
    {0x1.4bce0fccd8d3cp-4, 0x1.5dd9223873812p-9, 0x1.fc800ec98b4e0p-16, 0x1.54f38b846bc3ap-22,
     0x1.a2dcd5fd090b8p-29, 0x1.d2ced9a11b3b2p-36, 0x1.d14d245b82c59p-43, 0x1.959c0a96bb305p-50},
    {0x1.622d792d55d9cp-4, 0x1.6e405651767a5p-9, 0x1.0edd2f8e801e8p-15, 0x1.704e68fc4cbcdp-22,
     0x1.c9175e204ac02p-29, 0x1.004911a68069cp-35, 0x1.ffc0d9c8fec97p-43, 0x1.bc4af7370562cp-50},
    {0x1.799bdc50d70e5p-4, 0x1.7fbbed47ab028p-9, 0x1.20d1653ab7a5cp-15, 0x1.8e2a76a29f51dp-22,
     0x1.f3120cf7d6273p-29, 0x1.197228cb78da1p-35, 0x1.194d78fb7c9d9p-42, 0x1.e616d893d01ddp-50},
    {0x1.922b300ce6717p-4, 0x1.92625014029b0p-9, 0x1.343c2a625f818p-15, 0x1.aec6a69f427d1p-22,
     0x1.109623f0ba2c6p-28, 0x1.3519916e1b18dp-35, 0x1.351a494eb4f79p-42, 0x1.0991b7b88e6f6p-49},
    {0x1.abeee20886f42p-4, 0x1.a64bf82cf1ee3p-9, 0x1.49401935ed515p-15, 0x1.d26827c97af05p-22,
     0x1.29e72df04c616p-28, 0x1.537a6f57dd7cdp-35, 0x1.53754f821de5ep-42, 0x1.21c89ddbd634fp-49},
    {0x1.c6fbf95cea1b3p-4, 0x1.bb93a372d013cp-9, 0x1.60033261fdfa9p-15, 0x1.f95af98a4bfbfp-22,
     0x1.45b515dd07042p-28, 0x1.74d4557d2ec5dp-35, 0x1.748ea811aa91ep-42, 0x1.3bbe47f17c56ap-49},
    {0x1.e3693c9d3b289p-4, 0x1.d2568d39547a9p-9, 0x1.78af3284af8bcp-15, 0x1.11f94569cbac5p-21,
     0x1.643df22647c5dp-28, 0x1.996b6b105ac09p-35, 0x1.9897d8fc78ee7p-42, 0x1.577e4a17744e4p-49},
    {0x1.00a7adcd80354p-3, 0x1.eab4ace5729a9p-9, 0x1.9371ef5ae33a0p-15, 0x1.2945324436f9ep-21,
     0x1.85c55b188bda9p-28, 0x1.c18889cba8d9ap-35, 0x1.bfc3823c782afp-42, 0x1.75111e4f54696p-49},
    {0x1.10648ea225c59p-3, 0x1.02687d4fb3320p-8, 0x1.b07dbd308d0ddp-15, 0x1.42c36fd1012bdp-21,
     0x1.aa94c9bc3bb44p-28, 0x1.ed7954160099dp-35, 0x1.ea44ff6c8b567p-42, 0x1.947b9adbd5af9p-49},
    {0x1.20f9c9009a868p-3, 0x1.1068dd50c84b4p-8, 0x1.d009dd2249545p-15, 0x1.5eaaf3a426876p-21,
     0x1.d2fbf81224f6bp-28, 0x1.0ec820cc9fa21p-34, 0x1.0c27fd1d26e58p-41, 0x1.b5be6643664e1p-49},
    {0x1.3277257f78470p-3, 0x1.1f7067dadbb83p-8, 0x1.f252f4c078dd2p-15, 0x1.7d37e37ec729fp-21,
     0x1.ff5141e033badp-28, 0x1.2912506da63e0p-34, 0x1.250bf6c2d0705p-41, 0x1.d8d56b9930281p-49},
    {0x1.44edcb7014844p-3, 0x1.2f960abda64a7p-8, 0x1.0bcdc7d27cebap-14, 0x1.9eac02702fb22p-21,
     0x1.17f9029226770p-27, 0x1.45c94635e1f93p-34, 0x1.3fe7ccaf070aap-41, 0x1.fdb751f95bd7ap-49},
    {0x1.5870622a236b2p-3, 0x1.40f2e18d3402cp-8, 0x1.201655c604623p-14, 0x1.c34f23f47d807p-21,
     0x1.32a180936bbbcp-27, 0x1.651d69203e66ep-34, 0x1.5cd43431b2c0ep-41, 0x1.122a7d30fe981p-48},
    {0x1.6d133590e21c8p-3, 0x1.53a26b881123ap-8, 0x1.362b27bf608a6p-14, 0x1.eb6fa4f1eea84p-21,
     0x1.4fd85985944afp-27, 0x1.874165f5f9a13p-34, 0x1.7be8e3b503a50p-41, 0x1.264c839e3f831p-48},
    {0x1.82ec5e1d633cbp-3, 0x1.67c2c664e1b9cp-8, 0x1.4e38174cf74c9p-14, 0x1.0bb1753180554p-20,
     0x1.6fd7d75129fcep-27, 0x1.ac6a133906345p-34, 0x1.9d3c3850e6f61p-41, 0x1.3b33b88048eaap-48},
    {0x1.9a13ecbf66c30p-3, 0x1.7d74ee665ecdbp-8, 0x1.686d2b7b20d27p-14, 0x1.23c2f2b3854d7p-20,
     0x1.92de7916c1379p-27, 0x1.d4ce4c51076efp-34, 0x1.c0e2d5ef11036p-41, 0x1.50ce95ab9ddbbp-48},
    {0x1.b2a41aec365f4p-3, 0x1.94dd0418bfefcp-8, 0x1.84fef697ae39dp-14, 0x1.3e1ece2e95296p-20,
     0x1.b92f19d44e990p-27, 0x1.005361c1fd643p-33, 0x1.e6ef42fdd9495p-41, 0x1.6707ef04918a7p-48},
    {0x1.ccb97f394ecfbp-3, 0x1.ae22981f5e1f6p-8, 0x1.a426fa7ebd6a2p-14, 0x1.5afbdc4b2f78dp-20,
     0x1.e3111312c0120p-27, 0x1.1816e52ecb38fp-33, 0x1.07b8c06e74fe9p-40, 0x1.7dc6da66f0ecdp-48},
    {0x1.e87346e727501p-3, 0x1.c970fd7cccf12p-8, 0x1.c62413a4c62dap-14, 0x1.7a958c09e2f71p-20,
     0x1.08682d6cea5c9p-26, 0x1.31cf8823324edp-33, 0x1.1d3b512bf5521p-40, 0x1.94eea461b6416p-48},
    {0x1.02f9ba6392764p-2, 0x1.e6f7a2c2ae689p-8, 0x1.eb3aeb0ab598ep-14, 0x1.9d2c3156b72bfp-20,
     0x1.215ece1246f11p-26, 0x1.4d9bab96a2a3bp-33, 0x1.340430d3bcecbp-40, 0x1.ac5ed2f6d4867p-48},
    {0x1.12af92f75870bp-2, 0x1.0375394c896f9p-7, 0x1.09db37a056ca5p-13, 0x1.c30550f2b5c94p-20,
     0x1.3c972487da056p-26, 0x1.6b9a0f255f427p-33, 0x1.4c165bc75c999p-40, 0x1.c3f33750b8ce4p-48},
    {0x1.236f6e583b867p-2, 0x1.14c11e079afaap-7, 0x1.1ff42a494adfbp-13, 0x1.ec6bed490cc24p-20,
     0x1.5a3e52ff01739p-26, 0x1.8be9a1965cf79p-33, 0x1.6572baa1206fbp-40, 0x1.db840f1743ae8p-48},
    {0x1.354f692dfd331p-2, 0x1.277e919464b4fp-7, 0x1.3814ce378dfe4p-13, 0x1.0cd869dc9073dp-19,
     0x1.7a83e67965bd2p-26, 0x1.aea94cb12031bp-33, 0x1.8017f169ccc1cp-40, 0x1.f2e635bea2171p-48},
    {0x1.4867a82573738p-2, 0x1.3bcf8d0dd6548p-7, 0x1.526d92070ae4dp-13, 0x1.259574e99a976p-19,
     0x1.9d99d4362a302p-26, 0x1.d3f7bca452230p-33, 0x1.9c0231f0d3520p-40, 0x1.04f5b2eae5534p-47},
    {0x1.5cd2886563507p-2, 0x1.51d931d8ed2ecp-7, 0x1.6f331d273a420p-13, 0x1.409bbcfd1c794p-19,
     0x1.c3b4728980910p-26, 0x1.fbf32352bbf67p-33, 0x1.b92b122524206p-40, 0x1.1031450173f13p-47},
    {0x1.72acd43c7b156p-2, 0x1.69c40fa135e11p-7, 0x1.8e9e9e5b1fec2p-13, 0x1.5e1d3f6989e41p-19,
     0x1.ed0a6cd0a4e11p-26, 0x1.135c7bf871313p-32, 0x1.d7896745dd5e5p-40, 0x1.1b0c0e821487bp-47},
    {0x1.8a15fc56eaad4p-2, 0x1.83bc6f5962451p-7, 0x1.b0ee1db83086dp-13, 0x1.7e4f767049941p-19,
     0x1.0cea591eac7f1p-25, 0x1.2a32d9b894882p-32, 0x1.f71126b67daf3p-40, 0x1.256b4bdaeec69p-47},
    {0x1.a33055cd96e56p-2, 0x1.9ff2a3771e127p-7, 0x1.d664d20a49842p-13, 0x1.a16b7cd1932cap-19,
     0x1.25272f9f44142p-25, 0x1.428a452762117p-32, 0x1.0bd9a69905a55p-39, 0x1.2f3375e6eadf0p-47},
    {0x1.be215d6448baep-2, 0x1.be9b5d9f6f05bp-7, 0x1.ff4b797ad2a6bp-13, 0x1.c7ae2fc682c2bp-19,
     0x1.3f5a50abd4d5ep-25, 0x1.5c6f922c3251cp-32, 0x1.1caee68219bc3p-39, 0x1.384884d90793ep-47},
    {0x1.db12004f7c4e9p-2, 0x1.dff009f68c605p-7, 0x1.15f85aa863f76p-12, 0x1.f1584f0b319dbp-19,
     0x1.5ba34aa2d0de1p-25, 0x1.77eea9950cf46p-32, 0x1.2dfdc1eb94012p-39, 0x1.408e37c7da2e1p-47},
    {0x1.fa2eeadd8b4e6p-2, 0x1.0217982198b60p-6, 0x1.2e54b44b7070cp-12, 0x1.0f574d4e800bbp-18,
     0x1.7a228faf094bbp-25, 0x1.9512640900837p-32, 0x1.3fba1c44beb85p-39, 0x1.47e85fd0935f7p-47},
    {0x1.0dd46eb0ea03ap-1, 0x1.15ce6d88fe6eap-6, 0x1.48e88cb631d0ap-12, 0x1.27fcf6e8417fdp-18,
     0x1.9af95f128d6c5p-25, 0x1.b3e4651262697p-32, 0x1.51d650b09225ap-39, 0x1.4e3b2db3ba029p-47},
    {0x1.1fda83e194228p-1, 0x1.2b418280b9360p-6, 0x1.65e52a5e42f55p-12, 0x1.42c3abb161ad0p-18,
     0x1.be49ab9293f8dp-25, 0x1.d46cf6a6b6c7bp-32, 0x1.644339683bfb7p-39, 0x1.536b80bf18308p-47},
    {0x1.3346b6089a7e6p-1, 0x1.4299062d568f9p-6, 0x1.857f8a07d1931p-12, 0x1.5fd417155ce5ap-18,
     0x1.e435ff1248821p-25, 0x1.f6b2e593b42fdp-32, 0x1.76f03b70800fep-39, 0x1.575f35d059b5bp-47},
    {0x1.4838a443566f9p-1, 0x1.5c00968ae0b34p-6, 0x1.a7f092908eba7p-12, 0x1.7f59110915ec2p-18,
     0x1.0670adb93812ep-24, 0x1.0d5daf9c7bcd3p-31, 0x1.89cb569ad1847p-39, 0x1.59fd753aa142ap-47},
    {0x1.5ed2c4afe1f50p-1, 0x1.77a780b19ccccp-6, 0x1.cd75496e48139p-12, 0x1.a17fa48028411p-18,
     0x1.1c378c69f21ffp-24, 0x1.2044e87a43b10p-31, 0x1.9cc139ba31b33p-39, 0x1.5b2efe5ebe252p-47},
    {0x1.773aa176f85fap-1, 0x1.95c1046701534p-6, 0x1.f64f07ae9241fp-12, 0x1.c67713b270192p-18,
     0x1.338160b1604e2p-24, 0x1.340fe4d29fd4ap-31, 0x1.afbd5ae3885afp-39, 0x1.5ade6fd15afb4p-47},
    {0x1.91991a2975033p-1, 0x1.b6849b014800bp-6, 0x1.1161d7a09d728p-11, 0x1.ee70da0bb4ddap-18,
     0x1.4c5ff56bdaff7p-24, 0x1.48be6ed0df55cp-31, 0x1.c2aa13819b755p-39, 0x1.58f88afbf9d83p-47},
    {0x1.ae1aa9a6b5900p-1, 0x1.da2e41a07e891p-6, 0x1.298ef029e562dp-11, 0x1.0cd055d13a0efp-17,
     0x1.66e506f20e51cp-24, 0x1.5e4f46be3d760p-31, 0x1.d570bff659e7dp-39, 0x1.556c723c3c838p-47},
    {0x1.ccefb0c136845p-1, 0x1.007f635e2227fp-5, 0x1.43d69740a0db0p-11, 0x1.241e390b25452p-17,
     0x1.83222de204bd6p-24, 0x1.74c017f33ada2p-31, 0x1.e7f9e276165e2p-39, 0x1.502be0a0155dap-47},
    {0x1.ee4cc5d69424ep-1, 0x1.159e0d80bfa32p-5, 0x1.60632acb37b6dp-11, 0x1.3d3e235d2efb3p-17,
     0x1.a128c91bd9f90p-24, 0x1.8c0d6f7cceacdp-31, 0x1.fa2d48bdcfd72p-39, 0x1.492b5a7c40c23p-47},
};
}  // namespace detail

// x >= 0 (+inf: 0); a NaN or a negative x gives a NaN (never an index outside the table).
inline double erfcx_nonnegative(double x) {
    constexpr double kInvSqrtPi = 0.56418958354775628695;
    if (!(x >= 0)) return std::numeric_limits<double>::quiet_NaN();
    if (x > 50) {
        if (x > 5e7) return kInvSqrtPi / x;  // x^4 would overflow before the fraction matters
        const double x2 = x * x;             // ispi / (x + 0.5 / (x + 1 / (x + 1.5 / (x + 2 / x)))), expanded
        return kInvSqrtPi * (x2 * (x2 + 4.5) + 2) / (x * (x2 * (x2 + 5) + 3.75));
    }
    const double s = 256 / (4 + x);  // 64 y
    const int k = std::min(int(s), 63);
    const double t = 2 * (s - k) - 1;
    const double *c = detail::kErfcxChebyshev[k];
    return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * (c[5] + t * (c[6] + t * c[7]))))));
}

// erfc(x) = erfcx(x) exp(-x^2) for x >= 0, with the rounding of x^2 taken out of exp's argument
// (Dekker's product, inline where std::fma would be a call without -mfma): otherwise it would
// cost up to x^2 ulps, 4e-15 relative at x = 6.
inline double erfc_nonnegative(double x) {
    const double x2 = x * x;
    const double c = 134217729.0 * x, hi = c - (c - x), lo = x - hi;  // x = hi + lo, 26 bits each
    const double err = ((hi * hi - x2) + 2 * hi * lo) + lo * lo;      // x^2 = x2 + err exactly
    return erfcx_nonnegative(x) * (exp_nonpositive(-x2) * (1 - err));
}

}  // namespace vp
