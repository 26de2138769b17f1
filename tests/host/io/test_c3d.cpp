// C3D reader: the three processor formats, integer and float data, parameters, events, bad files, the lab trials.
#include "io/c3d_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

namespace {

// A minimal C3D writer for the tests: one parameter block, POINT, EVENT and PROCESSING groups, no analog data.
class C3dBuilder {
  public:
    explicit C3dBuilder(host::C3dProcessor p) : m_p(p) {}

    std::vector<uint8_t> build(const std::vector<std::string>& labels,
                               const std::vector<std::vector<glm::vec4>>& frames, float scale, float rate,
                               const std::vector<std::pair<std::string, float>>& events) {
        // Parameter block (block 2).
        std::vector<uint8_t> par(512, 0);
        par[0] = 1, par[1] = 0x50, par[2] = 1,
        par[3] = uint8_t(m_p == host::C3dProcessor::Intel ? 84
                         : m_p == host::C3dProcessor::Dec ? 85
                                                          : 86);
        m_pos = 4;
        m_buf = &par;
        group(1, "POINT");
        group(2, "EVENT");
        group(3, "PROCESSING");
        param(1, "USED", 2, {}, i16s({int16_t(labels.size())}));
        param(1, "SCALE", 4, {}, f32s({scale}));
        param(1, "RATE", 4, {}, f32s({rate}));
        param(1, "DATA_START", 2, {}, i16s({3}));
        param(1, "FRAMES", 2, {}, i16s({int16_t(frames.size())}));
        param(1, "UNITS", -1, {2}, chars({"mm"}, 2));
        size_t len = 1;
        for (const auto& l : labels) len = std::max(len, l.size());
        param(1, "LABELS", -1, {uint8_t(len), uint8_t(labels.size())}, chars(labels, len));
        std::vector<std::string> ctx, lab;
        std::vector<float> times;
        for (const auto& [l, t] : events)
            ctx.push_back("Left"), lab.push_back(l), times.push_back(0), times.push_back(t);
        param(2, "USED", 2, {}, i16s({int16_t(events.size())}));
        param(2, "CONTEXTS", -1, {4, uint8_t(events.size())}, chars(ctx, 4));
        param(2, "LABELS", -1, {11, uint8_t(events.size())}, chars(lab, 11));
        param(2, "TIMES", 4, {2, uint8_t(events.size())}, f32s(times));
        param(3, "Height", 4, {}, f32s({1450.0f}), true);
        // Header (block 1).
        std::vector<uint8_t> hdr(512, 0);
        hdr[0] = 2, hdr[1] = 0x50;
        put16(hdr, 2, int16_t(labels.size()));
        put16(hdr, 4, 0);
        put16(hdr, 6, 1);
        put16(hdr, 8, int16_t(frames.size()));
        putF(hdr, 12, scale);
        put16(hdr, 16, 3);
        putF(hdr, 20, rate);
        // Data (block 3 on).
        std::vector<uint8_t> data;
        for (const auto& fr : frames)
            for (const auto& v : fr)
                for (int k = 0; k < 4; ++k) {
                    size_t at = data.size();
                    if (scale < 0) {
                        data.resize(at + 4);
                        putF(data, at, v[k]);
                    } else {
                        data.resize(at + 2);
                        put16(data, at, int16_t(std::lround(k < 3 ? v[k] / scale : v[k])));
                    }
                }
        data.resize((data.size() + 511) / 512 * 512);
        std::vector<uint8_t> file = hdr;
        file.insert(file.end(), par.begin(), par.end());
        file.insert(file.end(), data.begin(), data.end());
        return file;
    }

  private:
    void put16(std::vector<uint8_t>& b, size_t at, int16_t v) const {
        const uint16_t u = uint16_t(v);
        if (m_p == host::C3dProcessor::Mips)
            b[at] = uint8_t(u >> 8), b[at + 1] = uint8_t(u);
        else
            b[at] = uint8_t(u), b[at + 1] = uint8_t(u >> 8);
    }
    void putF(std::vector<uint8_t>& b, size_t at, float f) const {
        if (m_p == host::C3dProcessor::Dec) f *= 4.0f; // VAX F is biased by 2 more in the exponent
        uint8_t e[4];
        std::memcpy(e, &f, 4);
        if (m_p == host::C3dProcessor::Intel)
            std::memcpy(&b[at], e, 4);
        else if (m_p == host::C3dProcessor::Mips)
            b[at] = e[3], b[at + 1] = e[2], b[at + 2] = e[1], b[at + 3] = e[0];
        else
            b[at] = e[2], b[at + 1] = e[3], b[at + 2] = e[0], b[at + 3] = e[1];
    }
    std::vector<uint8_t> i16s(std::vector<int16_t> v) const {
        std::vector<uint8_t> b(v.size() * 2);
        for (size_t i = 0; i < v.size(); ++i) put16(b, 2 * i, v[i]);
        return b;
    }
    std::vector<uint8_t> f32s(std::vector<float> v) const {
        std::vector<uint8_t> b(v.size() * 4);
        for (size_t i = 0; i < v.size(); ++i) putF(b, 4 * i, v[i]);
        return b;
    }
    static std::vector<uint8_t> chars(const std::vector<std::string>& s, size_t len) {
        std::vector<uint8_t> b;
        for (auto x : s) {
            x.resize(len, ' ');
            b.insert(b.end(), x.begin(), x.end());
        }
        return b;
    }
    void group(int id, const std::string& name) {
        auto& b = *m_buf;
        b[m_pos] = uint8_t(name.size());
        b[m_pos + 1] = uint8_t(int8_t(-id));
        std::memcpy(&b[m_pos + 2], name.data(), name.size());
        const size_t off = m_pos + 2 + name.size();
        put16(b, off, 3); // next entry after the offset word and a zero-length description
        b[off + 2] = 0;
        m_pos = off + 3;
    }
    void param(int group, const std::string& name, int type, std::vector<uint8_t> dims, std::vector<uint8_t> data,
               bool last = false) {
        auto& b = *m_buf;
        b[m_pos] = uint8_t(name.size());
        b[m_pos + 1] = uint8_t(group);
        std::memcpy(&b[m_pos + 2], name.data(), name.size());
        const size_t off = m_pos + 2 + name.size();
        size_t p = off + 2;
        b[p++] = uint8_t(int8_t(type));
        b[p++] = uint8_t(dims.size());
        for (uint8_t d : dims) b[p++] = d;
        if (!data.empty()) std::memcpy(&b[p], data.data(), data.size()); // an empty vector's data() may be null
        p += data.size();
        b[p++] = 0; // description length
        put16(b, off, last ? 0 : int16_t(p - off));
        m_pos = p;
    }
    host::C3dProcessor m_p;
    std::vector<uint8_t>* m_buf = nullptr;
    size_t m_pos = 0;
};

std::vector<std::vector<glm::vec4>> sampleFrames() {
    // Two markers over three frames (mm); the second is unseen (residual −1) in frame 1. LKneeAngles in degrees.
    return {{{100, 200, 300, 0}, {-10, 20, 30, 0}, {12.5f, 1, -2, 0}},
            {{110, 210, 310, 0}, {0, 0, 0, -1}, {40, 2, -3, 0}},
            {{120, 220, 320, 0}, {-30, 40, 50, 0}, {60, 3, -4, 0}}};
}

} // namespace

TEST(C3dReader, ReadsIntelDecAndMipsFloatAndIntegerFiles) {
    for (auto proc : {host::C3dProcessor::Intel, host::C3dProcessor::Dec, host::C3dProcessor::Mips}) {
        for (float scale : {-0.1f, 0.1f}) {
            const auto bytes = C3dBuilder(proc).build({"LHEE", "LTOE", "LKneeAngles"}, sampleFrames(), scale, 100.0f,
                                                      {{"Foot Strike", 0.015f}});
            auto r = host::parseC3d(bytes, "trial.c3d");
            ASSERT_TRUE(r.ok()) << r.error().message;
            EXPECT_EQ(r->processor, proc);
            const auto& c = r->clip;
            ASSERT_EQ(c.frameCount, 3u);
            EXPECT_NEAR(c.frameTime, 0.01, 1e-9);
            ASSERT_EQ(c.markerNames.size(), 2u) << "the angle output is not a marker";
            // Integer data carry a 0.1 mm quantisation step; floats are exact to float precision.
            const double tol = scale > 0 ? 0.06e-3 : 1e-6;
            EXPECT_NEAR(c.marker(2, 0).x, 0.120, tol);
            EXPECT_NEAR(c.marker(2, 1).z, 0.050, tol);
            EXPECT_TRUE(std::isnan(c.marker(1, 1).x)) << "a negative residual marks an unseen sample";
            ASSERT_EQ(c.angleOutputs.count("LKneeAngles"), 1u);
            EXPECT_NEAR(glm::degrees(c.angleOutputs.at("LKneeAngles")[1].x), 40.0, 0.06);
            ASSERT_EQ(c.events.size(), 1u);
            EXPECT_EQ(c.events[0].label, "Foot Strike");
            EXPECT_EQ(c.events[0].context, "Left");
            EXPECT_NEAR(c.events[0].time, 0.015, 1e-6);
            ASSERT_TRUE(c.subject.height.has_value());
            EXPECT_NEAR(*c.subject.height, 1.45, 1e-6) << "PROCESSING:Height in mm is read as metres";
        }
    }
}

TEST(C3dReader, WrongParameterBlockIsAnErrorNamingTheFile) {
    const auto good = C3dBuilder(host::C3dProcessor::Intel).build({"LHEE"}, {{{1, 2, 3, 0}}}, -1.0f, 100.0f, {});
    ASSERT_TRUE(host::parseC3d(good, "ok.c3d").ok());
    struct Case {
        std::vector<uint8_t> bytes;
        std::string expect;
    };
    std::vector<Case> cases;
    auto b = good;
    b[0] = 9; // parameter block past the end
    cases.push_back({b, "wrong parameter block"});
    b = good;
    b[512 + 3] = 42; // processor type
    cases.push_back({b, "processor type"});
    b = good;
    b[1] = 0x11; // header key
    cases.push_back({b, "not a C3D file"});
    b = good;
    // The first parameter's type byte (after the three group entries) made invalid.
    const size_t firstParam = 512 + 4 + (2 + 5 + 3) + (2 + 5 + 3) + (2 + 10 + 3);
    b[firstParam + 2 + 4 + 2] = 7;
    cases.push_back({b, "invalid type"});
    b = good;
    b.resize(1024 + 8); // data cut short
    cases.push_back({b, "truncated"});
    for (const auto& c : cases) {
        auto r = host::parseC3d(c.bytes, "bad.c3d");
        ASSERT_FALSE(r.ok()) << c.expect;
        EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
        EXPECT_NE(r.error().message.find("bad.c3d"), std::string::npos) << r.error().message;
        EXPECT_NE(r.error().message.find(c.expect), std::string::npos) << r.error().message;
    }
}

// A parameter's element count is the product of its dimensions (up to 255 of up to 255 each): it must be refused
// when it runs past the parameter section, not wrap a size_t past the bounds check and read outside the file (the
// heap overflow fuzz_c3d found). Two products that overflow 64 bits: 255^255, and 128^8 · 64 = 2^62, whose four-byte
// floats wrap the byte count to exactly 0, so that without the cap the check passed and the reader ran off the end.
TEST(C3dReader, ParameterDimensionsThatOverflowTheCountAreRefused) {
    const auto good = C3dBuilder(host::C3dProcessor::Intel).build({"LHEE"}, {{{1, 2, 3, 0}}}, -1.0f, 100.0f, {});
    // The first parameter (POINT:USED) after the three group entries: its type byte, then its dimension count.
    const size_t firstParam = 512 + 4 + (2 + 5 + 3) + (2 + 5 + 3) + (2 + 10 + 3);
    const size_t typeAt = firstParam + 2 + 4 + 2;
    struct Case {
        const char* what;
        int8_t type;
        std::vector<uint8_t> dims;
    };
    std::vector<uint8_t> wrapToZero(8, 128);
    wrapToZero.push_back(64);
    for (const Case& c :
         {Case{"255 dimensions of 255", 2, std::vector<uint8_t>(255, 255)}, Case{"2^62 floats", 4, wrapToZero}}) {
        auto b = good;
        b[typeAt] = uint8_t(c.type);
        b[typeAt + 1] = uint8_t(c.dims.size());
        std::copy(c.dims.begin(), c.dims.end(), b.begin() + long(typeAt + 2));
        ASSERT_LE(typeAt + 2 + c.dims.size(), size_t(1024)) << "the dimensions stay inside the parameter section";
        auto r = host::parseC3d(b, "overflow.c3d");
        ASSERT_FALSE(r.ok()) << c.what;
        EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
        EXPECT_NE(r.error().message.find("overflow.c3d"), std::string::npos) << r.error().message;
        EXPECT_NE(r.error().message.find("USED's data runs past the parameter section"), std::string::npos)
            << c.what << ": " << r.error().message;
    }
}
