// The kernels of nn_kernels.inl for CPUs with AVX2 and FMA (flags set in CMakeLists.txt).
#define DARKSLAM_NN_NS avx2
#define DARKSLAM_NN_ISA "avx2"
#define DARKSLAM_NN_VW 8
#define DARKSLAM_NN_MAX_BLOCK 8
#include "enhance/nn_kernels.inl"
