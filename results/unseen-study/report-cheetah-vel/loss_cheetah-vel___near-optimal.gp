set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/unseen-study/report/loss_cheetah-vel___near-optimal.png"
set title "training loss, cheetah-vel / near-optimal"
set xlabel "step"
set ylabel "train/loss (action MSE)"
set key outside right
set grid
plot "results/unseen-study/report/loss_cheetah-vel___near-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 1 notitle, "results/unseen-study/report/loss_cheetah-vel___near-optimal.dat" index 0 using 1:2 with lines lw 2 lt 1 title "mtdt (3 seeds)", "results/unseen-study/report/loss_cheetah-vel___near-optimal.dat" index 1 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 2 notitle, "results/unseen-study/report/loss_cheetah-vel___near-optimal.dat" index 1 using 1:2 with lines lw 2 lt 2 title "prompt-dt (3 seeds)", "results/unseen-study/report/loss_cheetah-vel___near-optimal.dat" index 2 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 3 notitle, "results/unseen-study/report/loss_cheetah-vel___near-optimal.dat" index 2 using 1:2 with lines lw 2 lt 3 title "harmodt-f (3 seeds)"
