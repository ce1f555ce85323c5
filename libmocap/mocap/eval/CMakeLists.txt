mocap_add_module(NAME eval
  SRCS evaluate.cc eval_chart.cc
  PUBLIC_LINK mocap_io mocap_core
  PRIVATE_LINK mocap_geometry nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)

mocap_add_test(MODULE eval NAME evaluate_test SRCS evaluate_test.cc
  LINK mocap_eval nlohmann_json::nlohmann_json)
