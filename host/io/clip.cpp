#include "io/clip.h"

namespace host {

int Clip::findJoint(const std::string& jointName) const {
    for (size_t i = 0; i < joints.size(); ++i)
        if (joints[i].name == jointName) return int(i);
    return -1;
}

int Clip::findMarker(const std::string& markerName) const {
    for (size_t i = 0; i < markerNames.size(); ++i)
        if (markerNames[i] == markerName) return int(i);
    return -1;
}

void Clip::globalPose(size_t frame, std::vector<glm::dvec3>& positions, std::vector<glm::dquat>& rotations) const {
    const size_t n = joints.size();
    positions.resize(n);
    rotations.resize(n);
    const glm::dvec3* t = localTranslation.data() + frame * n;
    const glm::dquat* r = localRotation.data() + frame * n;
    for (size_t j = 0; j < n; ++j) {
        const int p = joints[j].parent;
        if (p < 0) {
            positions[j] = t[j];
            rotations[j] = r[j];
        } else {
            positions[j] = positions[size_t(p)] + rotations[size_t(p)] * t[j];
            rotations[j] = rotations[size_t(p)] * r[j];
        }
    }
}

} // namespace host
