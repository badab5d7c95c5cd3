# SPDX-License-Identifier: MIT
# The GoogleTest cases labelled `slow` (kinetrack_add_test discovers every
# binary twice: these cases, and the others labelled `fast`). They are the
# cases that took 2 s or more in a warm full run on the 2-core development
# machine (ctest --test-dir build -j2, model caches in place); the rest run
# in about half a minute with `ctest --test-dir build -L fast -j2`.
# A renamed case would fall back to `fast`: the test `ctest.slow_tests_exist`
# checks that each name here is discovered.
set(KINETRACK_SLOW_TESTS
  AveragedIterations.TheMeanOfTheFinestIterationsTracksCloser
  RtbLayout.TracksTheHingedChainFromItsOwnConfiguration
  Configurations.DistortedFramesAreUndistortedAndTrackAsWell
  MotionPrediction.KeepsTheMotionThroughARestartAfterALostFrame
  MotionPrediction.HoldsTheMotionTheModalitiesDoNotSee
  Configurations.M3TLayoutLoadsUnchangedAndTracks
  Configurations.M3TSelfReferencingConfigRunsUnchanged
  Configurations.ObjectErrorsNameTheEntryOnce
  Configurations.PenDemoMultiRegionPatternTracks
  Configurations.PlyAndStlMeshesTrackLikeTheObj
  Configurations.RecordThenReplayGivesIdenticalFramesAndPoses
  Configurations.TextureModalityFusesWithRegionAndDepth
  Configurations.VideoColorCameraTracksLikeTheLoader
  ColorGlobalDetector.DepthPutsEveryMatchAtTheMeasuredDistance
  LineMatcher.GivesOpenCvsMatchesInItsOrderForAnyNumberOfThreads
  ColorGlobalDetector.FindsTheBodyInAColourImageWithoutAStartPose
  ColorGlobalDetector.TheAppearanceSearchTurnsAJugAboutItsAxis
  ColorGlobalDetector.TemplateCacheIsReadBackExactlyAndNeverTrustedBlindly
  Examples.ColdStartFindsTheBodyWithoutAStartPose
  Examples.ColdStartRgbdFindsTheBodyWithoutAStartPose
  DepthGlobalDetector.FindsTheBodyInNoisyDepthWithoutAStartPose
  DepthModality.FusedWithRegionBeatsEitherAlone
  Examples.ArticulatedObjectWithAConstraint
  Examples.MultiRegionBodyWithFixedBodies
  Examples.RegionDepthTextureOnATexturedBody
  Examples.RegionDepthWithMeasuredOcclusions
  Examples.SingleBodyRegionMatchesTheHandWiredTracker
  Examples.TwoBodiesOnOneCamera
  Examples.TwoColorCamerasAndOneDepthCamera
  M3TModelFiles.AreImportedAfterValidationAndTrackAsTheGeneratedModels
  M3TSequenceLayout.RealRgbdStillFrameThroughAnM3TConfig
  ModelCache.RoundTripIsBitIdenticalAndDeterministic
  RbotEvaluation.AStopKeepsTheFinishedSequencesOnly
  RbotEvaluation.ColdStartFindsTheBodyWithoutAnyPose
  RbotEvaluation.DetectEveryNthFrameMeasuresDetectionFromNoPose
  RbotEvaluation.FusedTrackingHandlesTheOccluderModelledOrMeasured
  RbotEvaluation.ResultsDoNotDependOnTheThreadCount
  RbotEvaluation.TextureFusesWithRegionAndDepth
  RbotEvaluation.TighterDepthWeightingTracksCloser
  RegionModality.MeasuredAndModeledOcclusionHandlingKeepTracking
  RegionModality.ConvergesFromTenDegreesAndTwoCentimetres
  RegionModality.TracksOneHundredFramesOfSmoothMotion
  Synth.AStoppedRunIsFinishedByTheSameCall
  TextureModality.FastInPlaneRotationTracksBetterWithTexture
  TextureModality.TextureAloneConvergesFromFiveDegreesAndOneCentimetre
  TrackingQuality.ColourOnlyRelocalisationFindsTheObjectElsewhere
  TrackingQuality.ObjectLeavesTheImageGoesLostAndIsFoundAgain
  TrackingQuality.RegionAndDepthFlagAWrongStartAndNotAGoodTrack
  TrackingQuality.RegionFlagsAWrongStartAndNotAGoodTrack
)
