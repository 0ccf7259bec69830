// The kernels of nn_kernels.inl for any x86-64 CPU (SSE2) (flags set in CMakeLists.txt).
#define DARKSLAM_NN_NS baseline
#define DARKSLAM_NN_ISA "baseline"
#define DARKSLAM_NN_VW 4
#define DARKSLAM_NN_MAX_BLOCK 8
#include "enhance/nn_kernels.inl"
