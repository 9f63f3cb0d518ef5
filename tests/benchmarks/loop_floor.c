/* The bench loop's 1 kHz cycle with nothing in it: no Python, no ROS, no model.
 *
 * Two processes share one page. The "rig" runs the absolute-deadline loop of
 * bench_nodes/sim_rig_node.py: it sleeps to `margin` before each tick, polls to the tick, checks
 * that the answer to the previous sample is in, and publishes the next sample (a sequence number
 * and a futex wake). The "model" waits on the futex, spins `work` seconds and answers. A cycle is
 * on time by the graph's rule: the previous answer in by the tick and the sample out within
 * 0.5 ms of it. Whatever misses here, any implementation of the loop misses on this machine.
 *
 * Run by loop_floor.py, which compiles it. Usage:
 *   loop_floor SECONDS RIG_CPU MODEL_CPU POLL(0|1) MARGIN_S WORK_S
 * prints one JSON line. POLL 1 holds /dev/cpu_dma_latency at 0 while it runs (idle CPUs poll),
 * as the graph's `cpu_latency: 0.0` does. Both processes ask for SCHED_FIFO 50; a refused
 * setting is reported in the JSON, not fatal.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/futex.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

typedef struct {
    _Atomic uint32_t sample; /* sequence number + 1 of the last sample out (0: none yet) */
    _Atomic uint32_t answer; /* sequence number + 1 of the last answer */
    _Atomic uint32_t stop;
    _Atomic int32_t model_fifo;
} Shared;

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void futex_wait(_Atomic uint32_t *word, uint32_t value) {
    syscall(SYS_futex, word, FUTEX_WAIT, value, NULL, NULL, 0);
}

static void futex_wake(_Atomic uint32_t *word) { syscall(SYS_futex, word, FUTEX_WAKE, 1, NULL, NULL, 0); }

static void sleep_until(double t) {
    struct timespec ts = {(time_t)t, (long)((t - (double)(time_t)t) * 1e9)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

/* Pin to `cpu` and ask for SCHED_FIFO 50; 1 if FIFO was granted. */
static int place(int cpu) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    sched_setaffinity(0, sizeof set, &set);
    struct sched_param param = {50};
    return sched_setscheduler(0, SCHED_FIFO, &param) == 0;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc != 7) {
        fprintf(stderr, "usage: loop_floor SECONDS RIG_CPU MODEL_CPU POLL(0|1) MARGIN_S WORK_S\n");
        return 2;
    }
    const double seconds = atof(argv[1]), margin = atof(argv[5]), work = atof(argv[6]);
    const int rig_cpu = atoi(argv[2]), model_cpu = atoi(argv[3]), poll = atoi(argv[4]);
    const long n = (long)(seconds * 1000.0);
    const double dt = 1e-3, tolerance = 5e-4;
    if (n < 2) {
        fprintf(stderr, "loop_floor: SECONDS %g gives fewer than 2 cycles\n", seconds);
        return 2;
    }
    int polling = 0;
    FILE *hold = NULL; /* kept open until exit: closing it ends the hold */
    if (poll) {
        int32_t zero = 0;
        hold = fopen("/dev/cpu_dma_latency", "wb");
        if (hold != NULL) {
            setvbuf(hold, NULL, _IONBF, 0);
            polling = fwrite(&zero, sizeof zero, 1, hold) == 1;
        }
    }
    size_t size = sizeof(Shared) + 2 * (size_t)n * sizeof(double);
    Shared *s = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (s == MAP_FAILED) {
        perror("loop_floor: mmap");
        return 1;
    }
    memset(s, 0, size);
    double *t_pub = (double *)(s + 1), *t_ans = t_pub + n;
    pid_t model = fork();
    if (model < 0) {
        perror("loop_floor: fork");
        return 1;
    }
    if (model == 0) {
        atomic_store(&s->model_fifo, place(model_cpu));
        uint32_t seen = 0;
        while (!atomic_load(&s->stop)) {
            uint32_t v = atomic_load(&s->sample);
            if (v == seen) {
                futex_wait(&s->sample, v);
                continue;
            }
            for (uint32_t u = seen + 1; u <= v; u++) { /* a backlog is answered in order, as the graph's model does */
                for (double until = now() + work; now() < until;) {
                }
                t_ans[u - 1] = now();
                atomic_store(&s->answer, u);
            }
            seen = v;
        }
        _exit(0);
    }
    int rig_fifo = place(rig_cpu);
    long misses = 0, late_answer = 0, late_publish = 0, groups = 0, run = 0, longest_run = 0;
    double worst_tick = 0.0;
    const double t0 = now() + 0.05;
    for (long k = 0; k < n; k++) {
        const double tick = t0 + (double)k * dt;
        if (tick - margin > now()) sleep_until(tick - margin);
        while (now() < tick) {
        }
        int missed = 0;
        if (k > 0 && atomic_load(&s->answer) < (uint32_t)k) {
            missed = 1;
            late_answer++;
        }
        t_pub[k] = now();
        atomic_store(&s->sample, (uint32_t)(k + 1));
        futex_wake(&s->sample);
        if (t_pub[k] - tick > worst_tick) worst_tick = t_pub[k] - tick;
        if (t_pub[k] - tick > tolerance) {
            missed = 1;
            late_publish++;
        }
        misses += missed;
        if (missed) {
            groups += run == 0;
            run++;
            if (run > longest_run) longest_run = run;
        } else {
            run = 0;
        }
    }
    sleep_until(now() + 2 * dt); /* the last answer */
    atomic_store(&s->stop, 1);
    atomic_store(&s->sample, 0);
    futex_wake(&s->sample);
    waitpid(model, NULL, 0);
    long answered = 0;
    for (long k = 0; k < n; k++) {
        if (t_ans[k] > 0.0) t_ans[answered++] = t_ans[k] - t_pub[k];
    }
    qsort(t_ans, (size_t)answered, sizeof(double), by_value);
    double p50 = answered ? t_ans[answered / 2] : -1.0, p99 = answered ? t_ans[(answered * 99) / 100] : -1.0;
    double mx = answered ? t_ans[answered - 1] : -1.0;
    printf("{\"cycles\": %ld, \"misses\": %ld, \"late_answer\": %ld, \"late_publish\": %ld, \"groups\": %ld, "
           "\"longest_group\": %ld, \"worst_tick_late_ms\": %.3f, \"answered\": %ld, \"p50_ms\": %.4f, "
           "\"p99_ms\": %.4f, \"max_ms\": %.4f, \"rig_fifo\": %s, \"model_fifo\": %s, \"polling\": %s}\n",
           n, misses, late_answer, late_publish, groups, longest_run, 1e3 * worst_tick, answered, 1e3 * p50,
           1e3 * p99, 1e3 * mx, rig_fifo ? "true" : "false", atomic_load(&s->model_fifo) ? "true" : "false",
           polling ? "true" : "false");
    if (hold != NULL) fclose(hold);
    return 0;
}
