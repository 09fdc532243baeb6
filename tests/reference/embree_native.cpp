// Native Embree 3 on the rays of `vkwave bench --traversal-only`: the
// strongest form of the peer (no Python between the loop and Embree).
//
//   g++ -O3 -march=native -std=c++17 tests/reference/embree_native.cpp -lembree3 -lpthread \
//       -o /tmp/embree_native
//   embree_native TRIS.bin RAYS.bin closest|occluded THREADS WIDTH ROUNDS
//
// TRIS.bin: 9 little-endian f32 per triangle (three corners); RAYS.bin: the
// bench's GpuRay records (origin, tmin, direction, tmax: 8 f32). WIDTH 1 uses
// rtcIntersect1 / rtcOccluded1 per ray, 4, 8 or 16 the packet calls over
// consecutive rays (camera rays are in scanline order, so a packet is a run
// of neighbouring pixels, as vkwave's subgroups get them). Threads take chunks of 1024 rays from a shared
// counter. Prints one JSON object: the median Mrays/s over ROUNDS passes
// (after one warm-up pass), the BVH build time and the hit fraction.
#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace {

struct Ray {
    float o[3], tmin, d[3], tmax;
};

std::vector<float> read_floats(const char* path) {
    std::ifstream f(path, std::ios::binary | std::ios::ate);
    if (!f) {
        std::fprintf(stderr, "embree_native: cannot open %s\n", path);
        std::exit(2);
    }
    std::streamsize n = f.tellg();
    f.seekg(0);
    std::vector<float> v(static_cast<size_t>(n) / sizeof(float));
    f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
    return v;
}

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// One packet of W rays starting at `first` (fewer at the end: invalid lanes).
template <int W, typename RH, typename R>
int trace_packet(RTCScene scene, const Ray* rays, size_t first, size_t n, bool occluded,
                 void (*isect)(const int*, RTCScene, RTCIntersectContext*, RH*),
                 void (*occl)(const int*, RTCScene, RTCIntersectContext*, R*)) {
    alignas(64) int valid[W];
    alignas(64) RH rh;
    R& r = rh.ray;
    for (int k = 0; k < W; ++k) {
        size_t i = first + static_cast<size_t>(k);
        valid[k] = i < n ? -1 : 0;
        const Ray& q = rays[i < n ? i : first];
        r.org_x[k] = q.o[0];
        r.org_y[k] = q.o[1];
        r.org_z[k] = q.o[2];
        r.dir_x[k] = q.d[0];
        r.dir_y[k] = q.d[1];
        r.dir_z[k] = q.d[2];
        r.tnear[k] = q.tmin;
        r.tfar[k] = q.tmax;
        r.time[k] = 0.0f;
        r.mask[k] = 0xFFFFFFFFu;
        r.id[k] = 0;
        r.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    }
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    int hits = 0;
    if (occluded) {
        occl(valid, scene, &ctx, &r);
        for (int k = 0; k < W; ++k) hits += valid[k] && r.tfar[k] < 0.0f;
    } else {
        isect(valid, scene, &ctx, &rh);
        for (int k = 0; k < W; ++k) hits += valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    }
    return hits;
}

int trace_one(RTCScene scene, const Ray& q, bool occluded) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = q.o[0];
    rh.ray.org_y = q.o[1];
    rh.ray.org_z = q.o[2];
    rh.ray.dir_x = q.d[0];
    rh.ray.dir_y = q.d[1];
    rh.ray.dir_z = q.d[2];
    rh.ray.tnear = q.tmin;
    rh.ray.tfar = q.tmax;
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    if (occluded) {
        rtcOccluded1(scene, &ctx, &rh.ray);
        return rh.ray.tfar < 0.0f;
    }
    rtcIntersect1(scene, &ctx, &rh);
    return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 7) {
        std::fprintf(stderr, "usage: %s TRIS.bin RAYS.bin closest|occluded THREADS WIDTH ROUNDS\n", argv[0]);
        return 2;
    }
    std::vector<float> tri = read_floats(argv[1]);
    std::vector<float> rf = read_floats(argv[2]);
    bool occluded = std::strcmp(argv[3], "occluded") == 0;
    int threads = std::atoi(argv[4]);
    int width = std::atoi(argv[5]);
    int rounds = std::atoi(argv[6]);
    if (threads < 1 || rounds < 1 || (width != 1 && width != 4 && width != 8 && width != 16)) {
        std::fprintf(stderr, "embree_native: THREADS >= 1, WIDTH 1, 4, 8 or 16, ROUNDS >= 1\n");
        return 2;
    }
    size_t ntri = tri.size() / 9, n = rf.size() / 8;
    const Ray* rays = reinterpret_cast<const Ray*>(rf.data());

    std::string cfg = "threads=" + std::to_string(threads);
    RTCDevice dev = rtcNewDevice(cfg.c_str());
    RTCScene scene = rtcNewScene(dev);
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* vb = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * ntri));
    unsigned* ib = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), ntri));
    std::memcpy(vb, tri.data(), ntri * 9 * sizeof(float));
    for (unsigned i = 0; i < 3 * ntri; ++i) ib[i] = i;
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    double b0 = now_s();
    rtcCommitScene(scene);
    double build_ms = (now_s() - b0) * 1e3;

    const size_t CHUNK = 1024;
    auto pass = [&](long& hits_out) {
        std::atomic<size_t> next{0};
        std::atomic<long> hits{0};
        auto work = [&]() {
            long h = 0;
            for (;;) {
                size_t first = next.fetch_add(CHUNK);
                if (first >= n) break;
                size_t last = std::min(n, first + CHUNK);
                if (width == 1) {
                    for (size_t i = first; i < last; ++i) h += trace_one(scene, rays[i], occluded);
                } else {
                    for (size_t i = first; i < last; i += static_cast<size_t>(width)) {
                        if (width == 4)
                            h += trace_packet<4, RTCRayHit4, RTCRay4>(scene, rays, i, last, occluded, rtcIntersect4,
                                                                      rtcOccluded4);
                        else if (width == 8)
                            h += trace_packet<8, RTCRayHit8, RTCRay8>(scene, rays, i, last, occluded, rtcIntersect8,
                                                                      rtcOccluded8);
                        else
                            h += trace_packet<16, RTCRayHit16, RTCRay16>(scene, rays, i, last, occluded,
                                                                         rtcIntersect16, rtcOccluded16);
                    }
                }
            }
            hits += h;
        };
        double t0 = now_s();
        std::vector<std::thread> ts;
        for (int k = 1; k < threads; ++k) ts.emplace_back(work);
        work();
        for (auto& t : ts) t.join();
        hits_out = hits;
        return now_s() - t0;
    };
    long hits = 0;
    pass(hits);  // warm-up
    std::vector<double> times;
    for (int r = 0; r < rounds; ++r) times.push_back(pass(hits));
    std::sort(times.begin(), times.end());
    double med = times[times.size() / 2];
    std::printf(
        "{\"triangles\": %zu, \"rays\": %zu, \"threads\": %d, \"width\": %d, \"query\": \"%s\", "
        "\"build_ms\": %.2f, \"median_s\": %.6f, \"mrays\": %.3f, \"hit_fraction\": %.6f}\n",
        ntri, n, threads, width, occluded ? "occluded" : "closest", build_ms, med, n / med / 1e6,
        static_cast<double>(hits) / static_cast<double>(n));
    rtcReleaseScene(scene);
    rtcReleaseDevice(dev);
    return 0;
}
