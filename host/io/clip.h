#pragma once
// A motion clip as the readers deliver it, in walkscan's frame: SI metres, seconds, radians, +Z up.
// A clip carries either a skeleton animation (BVH: joints with local transforms per frame) or marker trajectories and
// model outputs (C3D), or both; the DHM retargeting and the gait analysis read whichever is present.

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace host {

/// One joint of a clip's hierarchy. End sites are joints without channels (isEndSite).
struct ClipJoint {
    std::string name;       ///< as in the file; end sites are named "<parent>_End"
    int parent = -1;        ///< index into Clip::joints, -1 for a root; parents precede children
    glm::dvec3 offset{0.0}; ///< rest offset from the parent joint, metres, in the parent's frame (+Z up)
    bool isEndSite = false;
    bool hasPositionChannels = false; ///< the joint's translation is animated (replaces the offset, BVH convention)
};

/// A gait event the file itself records (C3D EVENT group), e.g. a force-plate foot strike.
struct ClipEvent {
    std::string context; ///< "Left", "Right" or "General"
    std::string label;   ///< "Foot Strike", "Foot Off", ...
    double time = 0;     ///< seconds from the clip's first frame
};

/// What a file says about its subject; absent values are nullopt.
struct SubjectParameters {
    std::optional<double> height;     ///< body height, metres
    std::optional<double> mass;       ///< body mass, kg
    std::optional<double> legLengthL; ///< leg length (ASIS to medial malleolus), metres
    std::optional<double> legLengthR;
    std::optional<double> kneeWidthL; ///< metres
    std::optional<double> kneeWidthR;
    std::optional<double> ankleWidthL; ///< metres
    std::optional<double> ankleWidthR;
    std::optional<double> markerDiameter; ///< metres
    std::string name;
};

/// A motion clip. Frames are uniformly spaced by frameTime.
struct Clip {
    std::string source;   ///< file it came from (for messages)
    std::string name;     ///< short name (file stem)
    double frameTime = 0; ///< seconds between frames (> 0)
    size_t frameCount = 0;

    // Skeleton animation (BVH). localTranslation/localRotation hold frameCount × joints.size() entries, frame-major.
    std::vector<ClipJoint> joints;
    std::vector<glm::dvec3>
        localTranslation;                  ///< metres, parent frame; the offset unless the joint has position channels
    std::vector<glm::dquat> localRotation; ///< parent frame; identity for end sites
    double unitScale = 1;                  ///< metres per file unit that the reader applied
    bool convertedFromYUp = false;         ///< the reader turned the file's +Y up into +Z up
    size_t droppedLeadingFrames = 0;       ///< calibration frames (a T-pose) the reader left out

    // Marker trajectories (C3D POINT): frameCount × markerNames.size(), frame-major, metres; invalid samples are NaN.
    std::vector<std::string> markerNames;
    std::vector<glm::dvec3> markers;
    /// Model outputs stored as points in the file whose values are angles (LHipAngles, LKneeAngles, ...): radians,
    /// frameCount entries each; invalid samples NaN. Key: the label as in the file.
    std::map<std::string, std::vector<glm::dvec3>> angleOutputs;

    std::vector<ClipEvent> events;
    SubjectParameters subject;

    double duration() const { return frameCount > 1 ? double(frameCount - 1) * frameTime : 0.0; }
    bool hasSkeleton() const { return !joints.empty(); }
    int findJoint(const std::string& jointName) const;
    int findMarker(const std::string& markerName) const;
    const glm::dvec3& marker(size_t frame, size_t index) const { return markers[frame * markerNames.size() + index]; }

    /// Global positions (metres) of every joint at one frame, by forward kinematics of the local transforms.
    void globalPose(size_t frame, std::vector<glm::dvec3>& positions, std::vector<glm::dquat>& rotations) const;
};

} // namespace host
