%YAML:1.0
# ORB extractor settings that keep the strongest corners rather than ORB-SLAM2's even spread:
# up to 20 quadtree nodes per wanted feature (the strongest corner of each, then the strongest
# of those) and features per pyramid level proportional to 1/scale, as cv::ORB and ORB-SLAM2
# share them. With these our extractor keeps as many consecutive-frame RANSAC inliers as
# cv::ORB on tum_fr1_rpy (docs/benchmarks.md, "ORB front end", quality). `darkslam run` does
# better with a spread (its default is 3, levels by area).
#
#   darkslam features --dataset DATA --config data/settings/orb_strongest.yaml
#   darkslam matches --dataset DATA --config data/settings/orb_strongest.yaml
ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
ORBextractor.quadtreeOversample: 20
ORBextractor.levelsByArea: 0
