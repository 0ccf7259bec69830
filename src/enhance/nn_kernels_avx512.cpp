// The kernels of nn_kernels.inl for CPUs with AVX-512 (F, VL, DQ, BW) (flags set in CMakeLists.txt).
#define DARKSLAM_NN_NS avx512
#define DARKSLAM_NN_ISA "avx512"
#define DARKSLAM_NN_VW 16
#define DARKSLAM_NN_MAX_BLOCK 16
#include "enhance/nn_kernels.inl"
