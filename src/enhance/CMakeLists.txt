# The low-light enhancement stage (see enhancer.h). The convolution kernels are compiled once
# per instruction set and chosen at run time (nn.cpp), so the library runs on any x86-64 CPU
# without -march flags and uses AVX2 or AVX-512 where present.
set(DARKSLAM_ENHANCE_KERNELS nn_kernels_baseline.cpp)
set(DARKSLAM_ENHANCE_X86 OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set(DARKSLAM_ENHANCE_X86 ON)
  list(APPEND DARKSLAM_ENHANCE_KERNELS nn_kernels_avx2.cpp nn_kernels_avx512.cpp)
  set_property(SOURCE nn_kernels_avx2.cpp APPEND PROPERTY COMPILE_OPTIONS -mavx2 -mfma)
  set_property(SOURCE nn_kernels_avx512.cpp APPEND PROPERTY COMPILE_OPTIONS
               -mavx512f -mavx512vl -mavx512dq -mavx512bw -mavx2 -mfma)
endif()
# The kernels and per-pixel loops want FMA contraction where the instruction set has it.
set_property(SOURCE ${DARKSLAM_ENHANCE_KERNELS} learned.cpp zerodce.cpp zerodcepp.cpp sci.cpp
             APPEND PROPERTY COMPILE_OPTIONS -ffp-contract=fast)

darkslam_module(enhance
  SOURCES enhancer.cpp spec.cpp light.cpp auto_enhance.cpp weights.cpp classical.cpp denoise.cpp onnx.cpp learned.cpp
          zerodce.cpp zerodcepp.cpp sci.cpp nn.cpp ${DARKSLAM_ENHANCE_KERNELS}
  DEPS darkslam::common darkslam::io opencv_core opencv_imgproc opencv_dnn opencv_ximgproc opencv_photo
       nlohmann_json::nlohmann_json fmt::fmt)
if(DARKSLAM_ENHANCE_X86)
  target_compile_definitions(darkslam_enhance PRIVATE DARKSLAM_NN_X86=1)
endif()
# The installed models (data/models, see cmake/install.cmake).
target_compile_definitions(darkslam_enhance PRIVATE
  DARKSLAM_INSTALL_MODELS_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/darkslam/models")
